// Opens a replay page in Debian's chromium, seeks to set times in three ways (the address's
// #t=, a hash change, the slider), and checks the page's counts against those the Rust side
// computed from the run's outputs; clicks a vehicle, plays, takes a screenshot, and fails on
// any console error. Usage: node replay.test.mjs PAGE.html EXPECT.json SHOT.png
import { chromium } from "playwright-core";
import { readFileSync } from "node:fs";
import { pathToFileURL } from "node:url";

const [page_path, expect_path, shot_path] = process.argv.slice(2);
const expected = JSON.parse(readFileSync(expect_path, "utf8"));
const executablePath = process.env.RIDEPOOL_CHROMIUM || "/usr/bin/chromium";
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };

const browser = await chromium.launch({
  executablePath,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const consoleErrors = [];
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  const url = pathToFileURL(page_path).href;
  const at = expected.times;
  const counts = async () => page.evaluate(() => {
    const v = (k) => Number(document.getElementById("stat-" + k).dataset.value);
    return { time: document.body.dataset.time, served: v("served"), waiting: v("waiting"),
      rejected: v("rejected"), declined: v("declined"), onboard: v("onboard"), idle: v("idle"),
      rebalancing: v("rebalancing"), in_service: v("in_service") };
  });
  const compare = async (e, how) => {
    await page.waitForFunction((c) => document.body.dataset.time === c, e.clock);
    const got = await counts();
    for (const k of Object.keys(e.counts)) {
      check(got[k] === e.counts[k], `${how} ${e.clock}: ${k} is ${got[k]} on the page, ${e.counts[k]} from the outputs`);
    }
  };
  // 1. Open at a time given in the address.
  const t0 = Date.now();
  await page.goto(url + "#t=" + at[0].clock);
  await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 30000 });
  const loadMs = Date.now() - t0;
  await compare(at[0], "opened at");
  // 2. A hash change.
  await page.evaluate((c) => { location.hash = "#t=" + c; }, at[1].clock);
  await compare(at[1], "hash change to");
  // 3. The slider.
  await page.evaluate((ms) => {
    const s = document.getElementById("slider");
    s.value = String(ms);
    s.dispatchEvent(new Event("input"));
  }, at[2].ms);
  await compare(at[2], "slider to");
  check((await page.evaluate(() => location.hash)) === "#t=" + at[2].clock, "the address follows the slider");
  // Click the vehicle the Rust side says is moving there; its panel opens.
  const v = expected.click_vehicle;
  const pos = await page.evaluate((v) => window.ridepool.screenPos(v), v);
  await page.mouse.click(pos[0], pos[1]);
  const info = await page.evaluate(() => {
    const b = document.getElementById("vehicle-info");
    return b.hidden ? "" : b.textContent;
  });
  check(info.startsWith("Vehicle " + v + " "), `clicking vehicle ${v} opens its panel (got "${info.slice(0, 60)}")`);
  await page.screenshot({ path: shot_path });
  // Play for a second of wall time at 60x: the clock moves on.
  const before = await page.evaluate(() => window.ridepool.time());
  await page.click("#play");
  await page.waitForTimeout(1000);
  await page.click("#play");
  const after = await page.evaluate(() => window.ridepool.time());
  check(after > before, `playing moves the clock (${before} -> ${after})`);
  const pageErrors = await page.evaluate(() => window.ridepool.errors());
  consoleErrors.push(...pageErrors);
  check(consoleErrors.length === 0, "console errors: " + consoleErrors.join(" | "));
  console.log(JSON.stringify({ loadMs, played_ms: after - before, failures }));
} finally {
  await browser.close();
}
process.exit(failures.length ? 1 : 0);
