// Opens a recording in swarm-view's page, in Debian's Chromium, headless (playwright-core): the file goes in
// through the page's own file input, then the timeline is scrubbed forward to T1 and back to T2, and after each
// the page's vehicles (window.skyswarmView) are written out for the C++ test to check against the recorded
// ground truth. A file that is not a recording must be refused with a reason.
//   node recording_check.mjs http://127.0.0.1:PORT/ FILE.mcap VEHICLES T1 T2 OUT_DIR SCREENSHOT.png
// Prints "done" (OUT_DIR/at-T1.json, OUT_DIR/at-T2.json, OUT_DIR/refused.json written), or "failed: why" and exits 1.
import fs from "node:fs";
import path from "node:path";
import { withPage } from "./headless_page.mjs";

const [url, file, vehiclesArg, t1Arg, t2Arg, outDir, screenshot] = process.argv.slice(2);
const vehicles = Number(vehiclesArg);

await withPage(url, async (page, problems) => {
  await page.waitForFunction(() => window.skyswarmView && window.skyswarmView.connected(), null, { timeout: 30000 });

  // Not a recording: refused, and the page says why.
  const bogus = path.join(outDir, "bogus.mcap");
  fs.writeFileSync(bogus, "this is not a recording\n");
  await page.setInputFiles("#open-recording", bogus);
  await page.waitForFunction(() => document.getElementById("recording-status").textContent.includes("bogus.mcap:"),
                             null, { timeout: 30000 });
  const refused = await page.evaluate(() => ({ status: document.getElementById("recording-status").textContent,
                                               recording: window.skyswarmView.recording() }));
  fs.writeFileSync(path.join(outDir, "refused.json"), JSON.stringify(refused));

  await page.setInputFiles("#open-recording", file);
  await page.waitForFunction(() => window.skyswarmView.recording() !== null &&
      !document.getElementById("timeline").hidden, null, { timeout: 120000 });
  const scrubTo = async (t, name) => {
    // As a user drags the slider: its value, then an input event.
    await page.evaluate((x) => {
      const s = document.getElementById("scrub");
      s.value = String(x);
      s.dispatchEvent(new Event("input"));
    }, t);
    await page.waitForFunction(([x, n]) => {
      const r = window.skyswarmView.recording();
      const v = window.skyswarmView.vehicles();
      return r && Math.abs(r.time - x) < 0.006 && v.length >= n && v.every((p) => Math.abs(p.t - x) <= 0.0501) &&
        window.skyswarmView.summary() && Math.abs(window.skyswarmView.summary().sim_time - x) <= 0.0501;
    }, [t, vehicles], { timeout: 30000 });
    await page.waitForTimeout(300);
    const seen = await page.evaluate(() => ({ recording: window.skyswarmView.recording(),
                                              vehicles: window.skyswarmView.vehicles(),
                                              entities: window.skyswarmView.entities(),
                                              summary: window.skyswarmView.summary(),
                                              scrub: document.getElementById("scrub").value }));
    seen.problems = problems.slice();
    fs.writeFileSync(path.join(outDir, name), JSON.stringify(seen));
  };
  await scrubTo(Number(t1Arg), "at-T1.json");
  await page.screenshot({ path: screenshot });
  await scrubTo(Number(t2Arg), "at-T2.json");
  process.stdout.write("done\n");
});
