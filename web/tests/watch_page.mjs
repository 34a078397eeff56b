// The watch page in Debian's headless Chromium (playwright-core), against a real run:
// the controllers are listed, their numbers move, and (with the operator identity) a select
// button puts another controller in charge, as the plant answers. Keeps a screenshot.
// usage: node watch_page.mjs URL SCREENSHOT.png SELECT_ID
// Prints one JSON line of what it measured; exits 1 on the first check that fails.
import { chromium } from "playwright-core";

const [url, screenshot, selectId] = process.argv.slice(2);
const fail = async (browser, page, what) => {
  console.error(`FAIL: ${what}`);
  if (page) await page.screenshot({ path: screenshot, fullPage: true });
  await browser.close();
  process.exit(1);
};

// As this machine's browser tests run it: no sandbox (root), and none of Chromium's own
// network traffic (it would try to reach Google's hosts); the page is on 127.0.0.1 only.
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const page = await browser.newPage({ viewport: { width: 1500, height: 950 } });
const errors = [];
page.on("pageerror", (e) => errors.push(String(e)));
await page.goto(url);

// Listed: a row per controller of the run.
await page.waitForSelector(`#board tr[data-controller="${selectId}"]`, { timeout: 30000 });
const ids = await page.$$eval("#board tbody tr", (rows) => rows.map((r) => r.dataset.controller));
const cell = (id, name) => page.textContent(`#board tr[data-controller="${id}"] td.${name}`);
const numbers = async () => ({
  frames: await page.evaluate(() => window.aeroWatch.frames),
  at: await page.evaluate(() => performance.now()),
  k: Number((await page.textContent("#run")).match(/period (\d+)/)[1]),
  commands: Object.fromEntries(await Promise.all(ids.map(async (id) => [id, Number(await cell(id, "commands"))]))),
});

// Their numbers move: every controller's command count and the plant's period grow.
const before = await numbers();
await page.waitForFunction(
  (b) => {
    const k = Number(document.getElementById("run").textContent.match(/period (\d+)/)[1]);
    return k > b.k + 200 && window.aeroWatch.frames > b.frames + 20;
  }, before, { timeout: 30000 }).catch(() => {});
const after = await numbers();
for (const id of ids) {
  if (!(after.commands[id] > before.commands[id])) {
    await fail(browser, page, `the commands of ${id} did not move: ${before.commands[id]} -> ${after.commands[id]}`);
  }
}
if (!(after.k > before.k)) await fail(browser, page, `the period did not move: ${before.k} -> ${after.k}`);
const updatesPerS = ((after.frames - before.frames) * 1000) / (after.at - before.at);
const pi = await cell(selectId, "pi");

// A select through the page: the plant's answer is shown, and the row goes in charge.
const inCharge = await page.textContent("#board tr.in-charge td.id");
if (inCharge === selectId) await fail(browser, page, `${selectId} is in charge already`);
await page.click(`#board tr[data-controller="${selectId}"] button.select`);
await page.waitForFunction(() => /select .*: .+/.test(document.getElementById("answer").textContent) &&
  !/waiting for the plant/.test(document.getElementById("answer").textContent), null, { timeout: 30000 })
  .catch(() => {});
const answer = await page.textContent("#answer");
const answerClass = await page.getAttribute("#answer", "class");
if (answerClass !== "good" || !answer.includes(selectId)) {
  await fail(browser, page, `the select was not applied: '${answer}'`);
}
await page.waitForSelector(`#board tr.in-charge[data-controller="${selectId}"]`, { timeout: 30000 })
  .catch(() => {});
const nowInCharge = await page.textContent("#board tr.in-charge td.id").catch(() => "");
if (nowInCharge !== selectId) await fail(browser, page, `after the select, in charge: '${nowInCharge}'`);
// Let the plots show a second of the new controller in charge, then keep the picture.
await page.waitForTimeout(1000);
await page.screenshot({ path: screenshot, fullPage: true });
if (errors.length > 0) await fail(browser, null, `page errors: ${errors.join("; ")}`);
console.log(JSON.stringify({ controllers: ids, updates_per_s: Number(updatesPerS.toFixed(1)),
  periods_seen: after.k - before.k, before_select_in_charge: inCharge, answer, pi_of_selected_as_shadow: pi }));
await browser.close();
