// The page in a real browser (Debian's Chromium, driven by playwright-core):
// `mecanum web` serves web/dist; the page runs paper scenario A at
// dt = 1e-3 for 30 s with FXAFC-G and STSMC and its metrics must equal the
// CLI's `mecanum run` of the same file to the last bit (the wall time
// aside); the canvas shows the robot where the trace says; a bad TOML shows
// its line:column; a slider reruns and changes the metrics; a trace CSV
// opens and animates; no console errors. Prints the targets' figures and
// saves screenshots in web/test-output/.
//
//   node tests/browser.mjs            (from web/, after scripts/web and a release build)
//   MECANUM_BIN=... CHROMIUM=...      (the binaries; defaults below)

import { chromium } from "playwright-core";
import { spawn, spawnSync } from "node:child_process";
import { mkdirSync, readFileSync, rmSync, writeFileSync, statSync, readdirSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const web = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const root = resolve(web, "..");
const bin = process.env.MECANUM_BIN ?? join(root, "target/release/mecanum");
const chromiumPath = process.env.CHROMIUM ?? "/usr/bin/chromium";
const out = join(web, "test-output");
rmSync(out, { recursive: true, force: true });
mkdirSync(out, { recursive: true });

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures += 1;
}

/** metrics.json without the lines that time the run. */
const untimed = (json) =>
  json
    .split("\n")
    .filter((l) => !l.includes('"wall_time_s"') && !l.includes('"steps_per_s"'))
    .join("\n");

// The CLI's runs of the same file.
const scenario = "scenarios/paper-nominal.toml";
const cli = {};
for (const controller of ["fxafc-g", "stsmc"]) {
  const dir = join(out, `cli-${controller}`);
  // Three runs, for the native run time's minimum.
  let wall = Infinity;
  let metricsJson = "";
  for (let n = 0; n < 3; n++) {
    const r = spawnSync(bin, ["run", scenario, "--controller", controller, "--t-end", "30", "--dt", "1e-3", "--out", dir, "--force"], { cwd: root, encoding: "utf8" });
    if (r.status !== 0) throw new Error(`mecanum run failed: ${r.stderr}`);
    metricsJson = readFileSync(join(dir, "metrics.json"), "utf8");
    wall = Math.min(wall, JSON.parse(metricsJson).runs[0].wall_time_s);
  }
  cli[controller] = { dir, metricsJson, wall, csv: join(dir, `nominal-${controller}.csv`) };
}

// `mecanum web` on a free port.
const server = spawn(bin, ["web", "--port", "0"], { cwd: root, stdio: ["ignore", "pipe", "inherit"] });
const url = await new Promise((resolveUrl, reject) => {
  let text = "";
  server.stdout.on("data", (d) => {
    text += d;
    const m = text.match(/http:\/\/127\.0\.0\.1:\d+\//);
    if (m) resolveUrl(m[0]);
  });
  server.on("exit", (code) => reject(new Error(`mecanum web exited with ${code}`)));
});

// Playwright's launch gives Chromium a fresh, empty profile of its own.
const browser = await chromium.launch({
  executablePath: chromiumPath,
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const problems = [];
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1500 } });
  page.on("console", (m) => m.type() === "error" && problems.push(`console: ${m.text()}`));
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));

  // Load: interactive (wasm instantiated, scenarios read, worker ready) within 1 s.
  await page.goto(url);
  await page.waitForFunction(() => window.mecanum?.ready === true, null, { timeout: 20000 }).catch(async (e) => {
    const status = await page.textContent("#status").catch(() => "?");
    throw new Error(`the page did not become ready (status ${JSON.stringify(status)}; ${problems.join("; ") || "no console errors"}): ${e.message}`);
  });
  const readyMs = await page.evaluate(() => window.mecanum.sinceNavigationMs);
  const wasm = readdirSync(join(web, "dist/assets")).find((f) => f.endsWith(".wasm"));
  const wasmBytes = statSync(join(web, "dist/assets", wasm)).size;
  console.log(`target: interactive ${readyMs.toFixed(0)} ms after navigation (<= 1000 ms); wasm module ${(wasmBytes / 1e6).toFixed(2)} MB (<= 3 MB)`);
  check(wasmBytes <= 3e6, "the wasm module is at most 3 MB");

  // At once, with no click: the boxes show what runs, and the default run
  // finishes with the headline figures first.
  const boxes = [await page.inputValue("#t-end"), await page.inputValue("#dt")];
  check(boxes[0] === "30" && boxes[1] === "0.001", `the t_end and dt boxes show what runs (${boxes.join(", ")})`);
  await page.waitForFunction(() => window.mecanum.runs >= 1 && window.mecanum.runFinished === true, null, { timeout: 60000 });
  const firstMetric = await page.$eval("#metrics table tr:nth-child(2) td", (td) => td.textContent);
  check(firstMetric.startsWith("ss_rmse"), `the page shows a run at once, its headline figures first (first row: ${firstMetric})`);

  // Scenario A at dt = 1e-3 for 30 s with FXAFC-G and STSMC (the page's default choice).
  await page.fill("#t-end", "30");
  await page.dispatchEvent("#t-end", "change");
  await page.fill("#dt", "1e-3");
  await page.dispatchEvent("#dt", "change");
  const selected = await page.$$eval("#controllers input:checked", (xs) => xs.map((x) => x.value));
  check(JSON.stringify(selected) === JSON.stringify(["fxafc-g", "stsmc"]), `FXAFC-G and STSMC are chosen (${selected})`);
  await page.click("#run");
  await page.waitForFunction(() => window.mecanum.runFinished === true && window.mecanum.runs >= 1, null, { timeout: 60000 });
  // Twice more, for the run time's minimum over three runs.
  for (let n = 2; n <= 3; n++) {
    await page.click("#run");
    await page.waitForFunction((n) => window.mecanum.runFinished === true && window.mecanum.runs >= n, n, { timeout: 60000 });
  }
  const results = await page.evaluate(() => window.mecanum.results);
  const timings = await page.evaluate(() => window.mecanum.timings);
  for (const c of ["fxafc-g", "stsmc"]) {
    const same = untimed(results[c].metricsJson) === untimed(cli[c].metricsJson);
    check(same, `${c}: the page's metrics.json equals the CLI's to the last bit (wall time aside)`);
    if (!same) writeFileSync(join(out, `page-${c}-metrics.json`), results[c].metricsJson);
    const csvSame = results[c].csv === readFileSync(cli[c].csv, "utf8");
    check(csvSame, `${c}: the page's trace CSV equals the CLI's byte for byte`);
    const best = Math.min(...timings[c]);
    console.log(`target: ${c} 30 s at dt = 1e-3 in the page ${best.toFixed(0)} ms, the fastest of ${timings[c].map((t) => t.toFixed(0)).join(", ")} (<= ${c === "stsmc" ? 300 : 1500} ms); native ${(cli[c].wall * 1000).toFixed(0)} ms; ratio ${(best / (cli[c].wall * 1000)).toFixed(2)}`);
  }

  // Scenario B (the disturbance d(t)) and the deploy configuration under the
  // noisy 1 kHz sensor: the page's numbers are the CLI's there too.
  for (const file of ["scenarios/paper-disturbed.toml", "scenarios/deploy/disturbed-1khz.toml"]) {
    const before = await page.evaluate(() => window.mecanum.runs);
    await page.selectOption("#scenario-select", file);
    await page.fill("#t-end", "30");
    await page.dispatchEvent("#t-end", "change");
    await page.fill("#dt", "1e-3");
    await page.dispatchEvent("#dt", "change");
    await page.click("#run");
    await page.waitForFunction((n) => window.mecanum.runs > n && window.mecanum.runFinished, before, { timeout: 60000 });
    const page_ = await page.evaluate(() => window.mecanum.results);
    for (const c of ["fxafc-g", "stsmc"]) {
      const dir = join(out, `cli-${c}-${file.split("/").pop().replace(".toml", "")}`);
      const r = spawnSync(bin, ["run", file, "--controller", c, "--t-end", "30", "--dt", "1e-3", "--out", dir], { cwd: root, encoding: "utf8" });
      const metricsJson = readFileSync(join(dir, "metrics.json"), "utf8");
      const stem = `${JSON.parse(metricsJson).runs[0].scenario}-${c}`;
      const same = r.status === 0 && untimed(metricsJson) === untimed(page_[c].metricsJson) && readFileSync(join(dir, `${stem}.csv`), "utf8") === page_[c].csv;
      check(same, `${file} ${c}: the page's metrics.json and trace CSV equal the CLI's`);
    }
  }
  await page.selectOption("#scenario-select", scenario);
  await page.fill("#t-end", "30");
  await page.dispatchEvent("#t-end", "change");
  await page.fill("#dt", "1e-3");
  await page.dispatchEvent("#dt", "change");
  {
    const before = await page.evaluate(() => window.mecanum.runs);
    await page.click("#run");
    await page.waitForFunction((n) => window.mecanum.runs > n && window.mecanum.runFinished, before, { timeout: 60000 });
  }

  // The canvas: the robot where the trace says at t = 12 s.
  await page.click("#play"); // pause the playback the run started
  await page.evaluate(() => {
    window.mecanum.state.playing = false;
  });
  await page.$eval("#scrub", (s) => {
    s.value = 12;
    s.dispatchEvent(new Event("input"));
  });
  await page.waitForTimeout(200);
  const trace = readFileSync(cli["fxafc-g"].csv, "utf8").split("\n");
  const header = trace[0].split(",");
  const row = trace.find((l) => l.startsWith("12,"))?.split(",").map(Number);
  const [x, y] = [row[header.indexOf("x")], row[header.indexOf("y")]];
  const seen = await page.evaluate(([x, y]) => {
    const canvas = document.getElementById("robot");
    const ctx = canvas.getContext("2d");
    const [px, py] = window.mecanum.toPixel(x, y);
    const all = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
    let inked = 0;
    for (let i = 0; i < all.length; i += 4) if (all[i] < 250 || all[i + 1] < 250 || all[i + 2] < 250) inked++;
    // The chassis around the robot's centre: tinted pixels of its colour.
    const near = ctx.getImageData(Math.round(px) - 6, Math.round(py) - 6, 13, 13).data;
    let tinted = 0;
    for (let i = 0; i < near.length; i += 4) if (near[i] > near[i + 2] + 8) tinted++;
    return { inked, share: inked / (all.length / 4), tinted, px, py };
  }, [x, y]);
  check(seen.share > 0.02, `the canvas is drawn (${(100 * seen.share).toFixed(1)} % of its pixels inked)`);
  check(seen.tinted > 20, `at t = 12 s FXAFC-G's chassis (red) is at the trace's pose (${x.toFixed(3)}, ${y.toFixed(3)}) m: ${seen.tinted} red-tinted pixels of 169 around pixel (${seen.px.toFixed(0)}, ${seen.py.toFixed(0)})`);
  await page.screenshot({ path: join(out, "page-run.png"), fullPage: true });
  await page.screenshot({ path: join(out, "page.png"), clip: { x: 0, y: 0, width: 1400, height: 1000 } });
  await (await page.$("#robot")).screenshot({ path: join(out, "robot.png") });

  // Frame time during playback, measured in the page with performance.now().
  await page.evaluate(() => {
    const f = window.mecanum.frames;
    f.count = 0;
    f.total = 0;
    f.max = 0;
    f.durations.length = 0;
    window.mecanum.state.t = 0;
    window.mecanum.state.speed = 5;
    window.mecanum.state.playing = true;
  });
  await page.waitForTimeout(3000);
  const frames = await page.evaluate(() => {
    const f = window.mecanum.frames;
    const d = [...f.durations].sort((a, b) => a - b);
    return { count: f.count, mean: f.total / f.count, p95: d[Math.floor(0.95 * (d.length - 1))], max: f.max };
  });
  console.log(`target: a frame draws in ${frames.mean.toFixed(2)} ms on average, p95 ${frames.p95.toFixed(2)} ms, max ${frames.max.toFixed(2)} ms over ${frames.count} frames (<= 16 ms)`);
  check(frames.count > 30, `playback draws frames (${frames.count} in 3 s)`);

  // A slider change reruns and changes the metrics.
  const before = await page.evaluate(() => window.mecanum.results.stsmc.metricsJson);
  const runs = await page.evaluate(() => window.mecanum.runs);
  await page.$eval('input[data-key="controllers.stsmc.gains.k1"]', (s) => {
    s.value = 800;
    s.dispatchEvent(new Event("input"));
  });
  await page.waitForFunction((n) => window.mecanum.runs > n && window.mecanum.runFinished, runs, { timeout: 60000 });
  const after = await page.evaluate(() => window.mecanum.results.stsmc.metricsJson);
  const command = await page.textContent("#cli-command");
  const k1 = command.match(/controllers\.stsmc\.gains\.k1=([^']+)'/)?.[1];
  check(after !== before, `moving the k1 slider (2 -> ${k1}) reran STSMC and changed its metrics`);
  const rerun = spawnSync(bin, ["run", scenario, "--controller", "stsmc", "--set", `controllers.stsmc.gains.k1=${k1}`, "--t-end", "30", "--dt", "1e-3", "--out", join(out, "cli-slider"), "--force"], { cwd: root, encoding: "utf8" });
  check(rerun.status === 0 && untimed(after) === untimed(readFileSync(join(out, "cli-slider/metrics.json"), "utf8")), `the page's command line (--set controllers.stsmc.gains.k1=${k1}) gives the CLI the same metrics`);

  // A bad TOML shows its line:column error, the CLI's message.
  const text = readFileSync(join(root, scenario), "utf8");
  const bad = text.replace("mass = 8.0 ", "mass = -8.0");
  await page.evaluate(() => (document.querySelector("details:has(#editor)").open = true));
  await page.fill("#editor", bad);
  await page.waitForSelector("#error:not([hidden])", { timeout: 5000 });
  const shown = await page.textContent("#error");
  const badFile = join(out, "bad.toml");
  writeFileSync(badFile, bad);
  const checked = spawnSync(bin, ["check", badFile], { cwd: root, encoding: "utf8" });
  const line = bad.split("\n").findIndex((l) => l.startsWith("mass = -8.0")) + 1;
  const message = shown.replace(/^.*?`robot\.mass`: /, "");
  check(shown.startsWith(`${scenario}:${line}:1: \`robot.mass\``), `a bad TOML shows ${JSON.stringify(shown)}`);
  check(checked.status === 2 && checked.stderr.includes(message.trim()), "the CLI's `check` of the same text gives the same message (exit 2)");
  await page.screenshot({ path: join(out, "page-error.png") });
  await page.fill("#editor", text);
  await page.waitForSelector("#error", { state: "hidden", timeout: 5000 });

  // A trace CSV of the CLI opens and animates.
  await page.setInputFiles("#open-csv", [cli["fxafc-g"].csv, cli.stsmc.csv]);
  await page.waitForFunction(() => window.mecanum.loaded?.length === 2, null, { timeout: 10000 });
  const loaded = await page.evaluate(() => window.mecanum.loaded);
  const t0 = await page.evaluate(() => window.mecanum.state.t);
  await page.waitForTimeout(800);
  const t1 = await page.evaluate(() => window.mecanum.state.t);
  check(loaded.every((l) => l.rows === 3001) && t1 > t0, `the CLI's trace CSVs open (${loaded.map((l) => `${l.label}: ${l.rows} rows`).join(", ")}) and play (t ${t0.toFixed(2)} -> ${t1.toFixed(2)} s)`);
  await page.screenshot({ path: join(out, "page-loaded.png"), fullPage: true });

  // Cancel: a long run stops at once and the page stays usable.
  await page.fill("#t-end", "100");
  await page.fill("#dt", "1e-4");
  await page.dispatchEvent("#dt", "change");
  await page.click("#run");
  await page.waitForTimeout(500);
  const alive = await page.evaluate(() => {
    const t = performance.now();
    return performance.now() - t < 50 && !document.getElementById("cancel").disabled;
  });
  await page.click("#cancel");
  await page.waitForFunction(() => !document.getElementById("run").disabled, null, { timeout: 10000 });
  check(alive && (await page.textContent("#status")) === "cancelled", "a long run leaves the page responsive and Cancel stops it");

  check(problems.length === 0, `no console errors${problems.length ? `: ${problems.join("; ")}` : ""}`);
} finally {
  await browser.close();
  server.kill();
}
console.log(failures ? `${failures} browser check(s) failed` : "every browser check passed");
process.exit(failures ? 1 : 0);
