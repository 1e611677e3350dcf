// What the page tests share: Debian's Chromium (or SKYSWARM_CHROMIUM), headless, drawing WebGL on the CPU
// with SwiftShader (no GPU, no display), one page opened at `url` whose errors are collected, and the
// scripts' ending: exit 0 once `body` is done, or "failed: why" on stdout and exit 1.
import { chromium } from "playwright-core";

export async function withPage(url, body) {
  let browser;
  try {
    browser = await chromium.launch({
      executablePath: process.env.SKYSWARM_CHROMIUM || "/usr/bin/chromium",
      headless: true,
      args: ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
    });
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const problems = [];
    page.on("pageerror", (e) => problems.push(e.message));
    await page.goto(url);
    await body(page, problems);
    await browser.close();
    process.exit(0);
  } catch (e) {
    process.stdout.write(`failed: ${String(e.message || e).split("\n")[0]}\n`);
    if (browser) await browser.close();
    process.exit(1);
  }
}
