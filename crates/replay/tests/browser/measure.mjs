// Measures a replay page in Debian's chromium: time until it is ready, frame rate while
// playing, and a screenshot. Not a test; the figures in docs/results.md ("Replay") come from it.
// Usage: [ZOOM=k,x,y] [CLICK=x,y] node measure.mjs PAGE.html HH:MM:SS SHOT.png [WIDTHxHEIGHT] [SELECT_VEHICLE]
import { chromium } from "playwright-core";
import { pathToFileURL } from "node:url";

const [pagePath, at, shot, size = "1600x1000", select] = process.argv.slice(2);
const [width, height] = size.split("x").map(Number);
const browser = await chromium.launch({
  executablePath: process.env.RIDEPOOL_CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const errors = [];
try {
  const page = await browser.newPage({ viewport: { width, height } });
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  const t0 = Date.now();
  await page.goto(pathToFileURL(pagePath).href + "#t=" + at);
  await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 120000 });
  const readyMs = Date.now() - t0;
  const decodeMs = await page.evaluate(() => window.ridepool.loadMs());
  await page.evaluate(() => { window.ridepool.play(60); });
  await page.waitForTimeout(5000);
  const fps = await page.evaluate(() => window.ridepool.fps());
  await page.evaluate((c) => { window.ridepool.pause(); location.hash = "#t=" + c; }, at);
  await page.waitForFunction((c) => document.body.dataset.time === c, at);
  // ZOOM=k,x,y: k wheel steps in at page position (x, y) before the screenshot.
  if (process.env.ZOOM) {
    const [k, x, y] = process.env.ZOOM.split(",").map(Number);
    await page.mouse.move(x, y);
    for (let i = 0; i < k; i++) await page.mouse.wheel(0, -240);
  }
  // CLICK=x,y: click the vehicle drawn nearest to that page position.
  if (process.env.CLICK) {
    const [x, y] = process.env.CLICK.split(",").map(Number);
    const p = await page.evaluate(([x, y]) => {
      let best = null, bd = Infinity;
      for (let v = 0; v < window.ridepool.meta.vehicles; v++) {
        const [a, b] = window.ridepool.screenPos(v);
        const d = (a - x) ** 2 + (b - y) ** 2;
        if (d < bd) { bd = d; best = [a, b]; }
      }
      return best;
    }, [x, y]);
    await page.mouse.click(p[0], p[1]);
  }
  if (select !== undefined && select !== "") await page.evaluate((v) => window.ridepool.select(+v), select);
  await page.screenshot({ path: shot });
  console.log(JSON.stringify({ readyMs, decodeMs: Math.round(decodeMs), fps: Math.round(fps * 10) / 10, errors }));
} finally {
  await browser.close();
}
