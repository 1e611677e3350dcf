// Drives swarm-view's page in Debian's Chromium, headless, with playwright-core: it waits until the page shows
// every vehicle and reads what the scene holds through the page's test hook (window.skyswarmView); then, once
// the bridge has been killed and started again by the C++ test, it waits for the page to show the swarm again
// and takes a screenshot.
//   node page_check.mjs http://127.0.0.1:PORT/ OUT_DIR VEHICLES SCREENSHOT.png
// It prints, one per line: "ready" (OUT_DIR/page-before.json written), "disconnected", "reconnected"
// (OUT_DIR/page-after.json written); or "failed: why" and exits 1.
import fs from "node:fs";
import path from "node:path";
import { withPage } from "./headless_page.mjs";

const [url, outDir, vehiclesArg, screenshot] = process.argv.slice(2);
const vehicles = Number(vehiclesArg);

function say(line) {
  process.stdout.write(`${line}\n`);
}

await withPage(url, async (page, problems) => {
  await page.check("#scans");  // the scans too (off by default)
  const hook = (fn, arg) => page.evaluate(fn, arg);
  await page.waitForFunction((n) => window.skyswarmView && window.skyswarmView.vehicles().length >= n &&
      window.skyswarmView.entities().includes("obstacles"), vehicles, { timeout: 60000 });
  await page.waitForTimeout(1500); // a few updates more: trails, plans, the status panel
  const before = await hook(() => ({ vehicles: window.skyswarmView.vehicles(), entities: window.skyswarmView.entities(),
                                     summary: window.skyswarmView.summary() }));
  before.problems = problems.slice();
  fs.writeFileSync(path.join(outDir, "page-before.json"), JSON.stringify(before));
  say("ready");
  await page.waitForFunction(() => !window.skyswarmView.connected(), null, { timeout: 60000 });
  say("disconnected");
  const newest = Math.max(...before.vehicles.map((v) => v.t));
  await page.waitForFunction((t) => window.skyswarmView.connected() &&
      window.skyswarmView.vehicles().filter((v) => v.t > t).length >= 1, newest, { timeout: 60000 });
  await page.waitForTimeout(1000);
  const after = await hook(() => ({ vehicles: window.skyswarmView.vehicles(), entities: window.skyswarmView.entities() }));
  after.problems = problems.slice();
  fs.writeFileSync(path.join(outDir, "page-after.json"), JSON.stringify(after));
  await page.screenshot({ path: screenshot });  // the swarm as the page shows it again, after the restart
  say("reconnected");
});
