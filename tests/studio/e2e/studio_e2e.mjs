// End to end: the real `occ studio` in headless Chromium, driven by playwright-core. Opens the
// printed URL, waits for the first frame, presses play, drags the timeline, picks a preset,
// orbits, exports a PNG, a glTF, an MP4 and a figure PDF and downloads them (checking each file:
// PNG signature, the Khronos glTF validator, ffprobe, %PDF-), and checks that the studio's state and the screenshots
// changed as they should. With --measure it also times frames while orbiting, input-to-frame
// latency and idle CPU (docs/PERFORMANCE.md). Exits non-zero on any failure, including a
// browser or module that cannot start: this test never skips.
//
//   node studio_e2e.mjs --occ build/bin/occ --work DIR [--screenshots DIR] [--real LABELS_NPZ] [--measure]
import { spawn, execFileSync } from "node:child_process";
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith("--")) acc.push([a.slice(2), all[i + 1] && !all[i + 1].startsWith("--") ? all[i + 1] : true]);
  return acc;
}, []));
const fail = (msg) => { console.error("studio e2e: FAIL: " + msg); process.exitCode = 1; throw new Error(msg); };
const log = (msg) => console.log("studio e2e: " + msg);
if (!args.occ || !args.work) { console.error("usage: studio_e2e.mjs --occ OCC --work DIR [--screenshots DIR] [--real LABELS_NPZ] [--measure]"); process.exit(2); }

let chromium;
try {
  chromium = createRequire(path.join(here, "node", "x.js"))("playwright-core").chromium;
} catch (e) {
  console.error("studio e2e: FAIL: playwright-core is not installed: run scripts/install-studio-e2e.sh (" + e.message + ")");
  process.exit(1);
}
// The Khronos glTF validator (scripts/install-deps.sh puts it in tests/exports_fig/node).
const gltfValidator = process.env.OCC_GLTF_VALIDATOR_DIR || path.join(here, "..", "..", "exports_fig", "node", "node_modules");
if (!fs.existsSync(path.join(gltfValidator, "gltf-validator"))) {
  console.error("studio e2e: FAIL: gltf-validator is not installed in " + gltfValidator + ": run scripts/install-deps.sh");
  process.exit(1);
}
const browserPath = process.env.OCC_CHROMIUM || "/usr/bin/chromium";
if (!fs.existsSync(browserPath)) { console.error("studio e2e: FAIL: no browser at " + browserPath + " (apt install chromium)"); process.exit(1); }

const work = path.resolve(args.work);
const shots = args.screenshots ? path.resolve(args.screenshots) : path.join(work, "screenshots");
fs.mkdirSync(shots, { recursive: true });

// Step 1: a small world and a forecast of it (built once, reused).
const data = path.join(work, "data"), forecast = path.join(work, "warp");
if (!fs.existsSync(path.join(work, "complete"))) {
  fs.rmSync(work, { recursive: true, force: true });
  fs.mkdirSync(work, { recursive: true });
  execFileSync(args.occ, ["generate", "--out", data, "--scenes", "2", "--frames", "12", "--seed", "11",
                          "--val-ratio", "1", "--no-lidar-mask", "--quiet"], { stdio: "inherit" });
  execFileSync(args.occ, ["forecast", "--method", "warp", "--data", data, "--out", forecast, "--quiet"], { stdio: "inherit" });
  fs.writeFileSync(path.join(work, "complete"), "ok\n");
  fs.mkdirSync(shots, { recursive: true });
}

// Step 2: the studio, and its URL from the one line it prints.
const exportsDir = path.join(work, "exports");
fs.rmSync(exportsDir, { recursive: true, force: true });
const startStudio = async (argv) => {
  const proc = spawn(args.occ, ["studio"].concat(argv), { stdio: ["ignore", "pipe", "pipe"] });
  const st = { proc, stderr: "" };
  proc.stderr.on("data", (d) => { st.stderr += d; });
  st.url = await new Promise((resolve, reject) => {
    let out = "";
    const timer = setTimeout(() => reject(new Error("no URL within 60 s; stderr:\n" + st.stderr)), 60000);
    proc.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/studio: (http:\/\/\S+\?token=[0-9a-f]{32})/);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    proc.on("exit", (code) => reject(new Error("occ studio exited with " + code + ":\n" + st.stderr)));
  });
  return st;
};
const stopStudio = async (st) => {
  st.proc.kill("SIGTERM");
  await new Promise((r) => {
    if (st.proc.exitCode !== null) return r();
    const t = setTimeout(r, 5000);
    st.proc.on("exit", () => { clearTimeout(t); r(); });
  });
};
const main = await startStudio([data, "-f", forecast, "--exports", exportsDir].concat(args.measure ? ["--log-frames"] : []));
const studio = main.proc, url = main.url;
log("studio at " + url.replace(/token=.*/, "token=..."));

let browser;
const results = {};
try {
  browser = await chromium.launch({ executablePath: browserPath, headless: true,
                                    args: ["--no-sandbox", "--headless=new"] });
  const context = await browser.newContext({ viewport: { width: 1280, height: 720 }, deviceScaleFactor: 1,
                                             acceptDownloads: true });
  const page = await context.newPage();
  const state = () => page.evaluate(() => window.studio && window.studio.state);
  const waitState = async (pred, what, timeout = 20000) => {
    const t0 = Date.now();
    for (;;) {
      const s = await state();
      if (s && pred(s)) return s;
      if (Date.now() - t0 > timeout) fail("timed out waiting for " + what + "; last state " + JSON.stringify(s && { ...s, widgets: undefined }));
      await page.waitForTimeout(50);
    }
  };
  const centre = (s, name) => {
    const r = s.widgets[name];
    if (!r) fail("the state names no widget " + name);
    return { x: r[0] + r[2] / 2, y: r[1] + r[3] / 2 };
  };
  const click = async (s, name) => {
    const p = centre(s, name);
    await page.mouse.move(p.x, p.y);
    await page.mouse.down();
    await page.waitForTimeout(60);
    await page.mouse.up();
  };
  const frames = () => page.evaluate(() => window.studio.frames);
  // Presses an export button and waits for the file: the export runs in the background, so the
  // UI keeps drawing (a progress bar) until the download message comes.
  const exportAndDownload = async (st, name) => {
    const downloadPromise = page.waitForEvent("download", { timeout: 60000 });
    await click(st, name);
    return await downloadPromise;
  };
  const shot = async (name) => {
    await page.waitForTimeout(300);  // the last frame drawn
    const file = path.join(shots, name + ".png");
    const png = await page.screenshot({ path: file });
    return png;
  };

  // Step 3: open the URL, wait for the first frame; the token leaves the address bar.
  await page.goto(url);
  let s = await waitState((x) => x.width === 1280 && x.height === 720, "the first 1280x720 frame");
  await page.waitForFunction(() => window.studio.frames > 0);
  if (page.url().includes("token=")) fail("the token stayed in the address bar");
  if (s.panels !== 3) fail("expected 3 viewports (truth, forecast, diff), got " + s.panels);
  const first = await shot("studio-overview");
  log("first frame: scene " + s.scene_name + ", frame " + s.frame + "/" + s.frames);

  // Step 4: play, see the frame advance, pause.
  const frameBefore = s.frame;
  await click(s, "play");
  s = await waitState((x) => x.playing, "playing");
  s = await waitState((x) => x.frame !== frameBefore, "playback to advance the frame", 10000);
  await click(s, "play");
  s = await waitState((x) => !x.playing, "paused");
  log("play advanced frame " + frameBefore + " -> " + s.frame);

  // Step 5: drag the timeline to its end.
  const t = s.widgets.timeline;
  await page.mouse.move(t[0] + 4, t[1] + t[3] / 2);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(t[0] + 4 + (t[2] - 6) * i / 10, t[1] + t[3] / 2);
    await page.waitForTimeout(30);
  }
  await page.mouse.up();
  s = await waitState((x) => x.frame === x.frames - 1, "the timeline drag to reach the last frame");
  const scrubbed = await shot("studio-scrubbed");
  log("timeline drag -> frame " + s.frame);
  // And back to the frame we started at (it has a forecast): where ImGui 1.86's SliderInt puts
  // that value (2 px padding, a grab of width/(range+1), at least 10 px).
  const slider = t[2] - 4, grab = Math.max(slider / s.frames, 10);
  const target = t[0] + 2 + grab / 2 + (slider - grab) * frameBefore / (s.frames - 1);
  const startX = t[0] + t[2] - 3;
  await page.mouse.move(startX, t[1] + t[3] / 2);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(startX + (target - startX) * i / 10, t[1] + t[3] / 2);
    await page.waitForTimeout(30);
  }
  await page.mouse.up();
  s = await waitState((x) => x.frame === frameBefore, "the timeline drag back to frame " + frameBefore);

  // Step 6: a preset.
  await click(s, "preset_bev");
  s = await waitState((x) => x.preset === "bev" && !x.camera_moved, "the bev preset");
  const bev = await shot("studio-bev");
  if (Buffer.compare(bev, scrubbed) === 0) fail("the bev preset did not change the picture");
  if (Buffer.compare(first, scrubbed) === 0) fail("scrubbing did not change the picture");
  log("preset bev");

  // Step 7: orbit in the first viewport.
  await click(s, "preset_overview");
  s = await waitState((x) => x.preset === "overview", "the overview preset");
  const v = s.widgets.viewport_0;
  const yaw0 = s.yaw;
  await page.mouse.move(v[0] + v[2] * 0.3, v[1] + v[3] * 0.5);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) { await page.mouse.move(v[0] + v[2] * (0.3 + 0.04 * i), v[1] + v[3] * 0.5); await page.waitForTimeout(30); }
  await page.mouse.up();
  s = await waitState((x) => x.camera_moved && Math.abs(x.yaw - yaw0) > 5, "the orbit drag to turn the camera");
  await shot("studio-orbit");
  log("orbit yaw " + yaw0.toFixed(1) + " -> " + s.yaw.toFixed(1));

  // Step 8: hover shows the voxel under the mouse.
  await page.mouse.move(v[0] + v[2] * 0.5, v[1] + v[3] * 0.6);
  await page.mouse.move(v[0] + v[2] * 0.5 + 1, v[1] + v[3] * 0.6);
  s = await waitState((x) => x.hover && x.hover.truth >= 0, "a hover read-out");
  await shot("studio-hover");
  log("hover voxel " + JSON.stringify(s.hover));

  // Step 9: export a PNG; it is made in the background and the browser downloads it.
  const download = await exportAndDownload(s, "export_png");
  const saved = path.join(work, "downloaded-" + download.suggestedFilename());
  await download.saveAs(saved);
  const png = fs.readFileSync(saved);
  if (png.length < 1000 || png.toString("latin1", 1, 4) !== "PNG") fail("the download is not a PNG: " + saved);
  const pngWidth = png.readUInt32BE(16), pngHeight = png.readUInt32BE(20);
  const sum = [0, 1, 2].map((i) => s.widgets["viewport_" + i][2]).reduce((a, b) => a + b, 0);
  if (Math.abs(pngWidth - (sum + 8)) > 3) fail("exported PNG is " + pngWidth + " wide, viewports sum to " + (sum + 8));
  const pngMessage = (await page.evaluate(() => window.studio.downloads)).slice(-1)[0];
  if (!/^occ render \S+:\S+:\d+ --view custom --eye /.test(pngMessage.command || ""))
    fail("the PNG export names no occ render command for its truth panel: " + pngMessage.command);
  const exported = fs.readFileSync(path.join(exportsDir, download.suggestedFilename()));
  if (Buffer.compare(exported, png) !== 0) fail("the download differs from the exported file");
  log("downloaded " + download.suggestedFilename() + " (" + pngWidth + "x" + pngHeight + ", " + png.length + " bytes)");

  // Step 9b: a glTF of the frame, the same way; the Khronos validator must accept it.
  const glb = await exportAndDownload(s, "export_gltf");
  const glbPath = path.join(work, "downloaded-" + glb.suggestedFilename());
  await glb.saveAs(glbPath);
  if (fs.readFileSync(glbPath).toString("latin1", 0, 4) !== "glTF") fail("the glTF download is not a GLB: " + glbPath);
  const glbMessage = (await page.evaluate(() => window.studio.downloads)).slice(-1)[0];
  if (!/^occ export-mesh \S+:\S+:\d+ -o /.test(glbMessage.command || ""))
    fail("the glTF export names no occ export-mesh command: " + glbMessage.command);
  try {
    const report = execFileSync("node", [path.join(here, "..", "..", "exports_fig", "validate_gltf.js"), gltfValidator, glbPath],
                                { encoding: "utf8" });
    log("downloaded " + glb.suggestedFilename() + ": " + report.trim().split("\n")[0]);
  } catch (e) {
    fail("the Khronos glTF validator rejects " + glbPath + ": " + (e.stdout || "") + (e.stderr || e.message));
  }

  // Step 9c: an MP4 of the scene. It takes a while, so the UI must stay live meanwhile: the
  // progress bar shows and a key still moves the frame before the download comes.
  const mp4Promise = page.waitForEvent("download", { timeout: 240000 });
  await click(s, "export_mp4");
  s = await waitState((x) => x.widgets.export_progress, "the MP4 export's progress bar");
  const fBusy = s.frame;
  await page.keyboard.press("ArrowLeft");
  // A frame drawn for the key while the progress bar is still up: the export is not in the way.
  s = await waitState((x) => x.frame === fBusy - 1 && x.widgets.export_progress,
                      "the left arrow to step a frame back while the MP4 export runs");
  await page.keyboard.press("ArrowRight");
  s = await waitState((x) => x.frame === fBusy, "the right arrow to step forward again");
  const mp4 = await mp4Promise;
  const mp4Path = path.join(work, "downloaded-" + mp4.suggestedFilename());
  await mp4.saveAs(mp4Path);
  let probe;
  try {
    probe = JSON.parse(execFileSync("ffprobe", ["-v", "error", "-count_frames", "-show_streams", "-show_format",
                                                "-of", "json", mp4Path], { encoding: "utf8" }));
  } catch (e) {
    fail("ffprobe cannot read the MP4 download " + mp4Path + ": " + (e.stderr || e.message));
  }
  const video = (probe.streams || []).find((x) => x.codec_type === "video");
  if (!video) fail("the MP4 download has no video stream: " + JSON.stringify(probe));
  if (video.width !== 1280 || video.height !== 720) fail("the MP4 is " + video.width + "x" + video.height + ", not 1280x720");
  if (!(+video.nb_read_frames >= 2)) fail("the MP4 has " + video.nb_read_frames + " frames");
  const mp4Message = (await page.evaluate(() => window.studio.downloads)).slice(-1)[0];
  if (!/^occ video \S+:\S+ /.test(mp4Message.command || "")) fail("the MP4 export names no occ video command: " + mp4Message.command);
  log("downloaded " + mp4.suggestedFilename() + ": " + video.codec_name + " " + video.width + "x" + video.height + ", " +
      video.nb_read_frames + " frames; the UI stayed live during the export");

  // Step 9d: the paper figure as a PDF.
  const pdfPromise = page.waitForEvent("download", { timeout: 240000 });
  await click(s, "export_figure_pdf");
  const pdf = await pdfPromise;
  const pdfPath = path.join(work, "downloaded-" + pdf.suggestedFilename());
  await pdf.saveAs(pdfPath);
  if (fs.readFileSync(pdfPath).toString("latin1", 0, 5) !== "%PDF-") fail("the figure download is not a PDF: " + pdfPath);
  const pdfMessage = (await page.evaluate(() => window.studio.downloads)).slice(-1)[0];
  if (!/^occ figure \S+:\S+:\d+ -f /.test(pdfMessage.command || "")) fail("the figure export names no occ figure command: " + pdfMessage.command);
  log("downloaded " + pdf.suggestedFilename() + " (" + fs.statSync(pdfPath).size + " bytes)");

  // Step 10: keys: right arrow steps back from... the last frame is the end; left steps back.
  const f0 = s.frame;
  await page.keyboard.press("ArrowLeft");
  s = await waitState((x) => x.frame === f0 - 1, "the left arrow to step a frame back");

  if (args.measure) {
    // Input-to-frame: a key press that changes the picture, until the next frame is drawn.
    const lat = [];
    for (let i = 0; i < 20; i++) {
      const before = await frames();
      const t0 = await page.evaluate(() => performance.now());
      await page.keyboard.press(i % 2 ? "ArrowRight" : "ArrowLeft");
      await page.waitForFunction((n) => window.studio.frames > n, before);
      const t1 = await page.evaluate(() => window.studio.lastFrameAt);
      lat.push(t1 - t0);
      await page.waitForTimeout(100);
    }
    lat.sort((a, b) => a - b);
    results.latency_ms = { median: lat[10], p90: lat[18], max: lat[19] };
    // Orbiting: continuous drag for 4 s; frames drawn per second, and the studio's CPU time per
    // frame drawn (user + system, all its threads; what bounds the frame rate on an idle machine).
    const cpu = () => { const f = fs.readFileSync("/proc/" + studio.pid + "/stat", "utf8").split(") ")[1].split(" "); return (+f[11] + +f[12]); };
    await click(s, "preset_chase");
    await page.waitForTimeout(500);
    const f1 = await frames();
    const cpuOrbit = cpu();
    const tStart = Date.now();
    await page.mouse.move(v[0] + v[2] * 0.2, v[1] + v[3] * 0.5);
    await page.mouse.down();
    let k = 0;
    while (Date.now() - tStart < 4000) {
      k++;
      await page.mouse.move(v[0] + v[2] * (0.2 + 0.3 * Math.sin(k / 20)), v[1] + v[3] * (0.5 + 0.1 * Math.cos(k / 15)));
      await page.waitForTimeout(16);
    }
    await page.mouse.up();
    const elapsed = (Date.now() - tStart) / 1000;
    const orbitFrames = (await frames()) - f1;
    results.orbit_fps = orbitFrames / elapsed;
    results.orbit_cpu_ms_per_frame = 10 * (cpu() - cpuOrbit) / Math.max(1, orbitFrames);  // 100 ticks/s
    results.load_average = fs.readFileSync("/proc/loadavg", "utf8").split(" ").slice(0, 3).map(Number);
    // Idle: nothing happens for 5 s; the studio's CPU time over that span.
    await page.mouse.move(5, 5);
    await page.waitForTimeout(1500);
    const c0 = cpu(), w0 = Date.now();
    await page.waitForTimeout(5000);
    const ticks = cpu() - c0;
    results.idle_cpu_percent = 100 * (ticks / 100) / ((Date.now() - w0) / 1000);
    log("measured " + JSON.stringify(results));
    fs.writeFileSync(path.join(work, "measure.json"), JSON.stringify(results, null, 2));
    fs.writeFileSync(path.join(work, "studio-stderr.log"), main.stderr);
  }
  // Step 10b: the Ask window. Without --world-model it draws no input (it says how to enable it).
  s = await state();
  if (!s.widgets.ask_window || s.widgets.ask_input) fail("without --world-model the Ask window should show no input");
  // With a world model whose weights are not weights: the question goes to an `occ ask` child of
  // the studio's own executable, the panel is busy, then shows the child's error; the studio lives on.
  const fakeRun = path.join(work, "fake-run");
  fs.mkdirSync(fakeRun, { recursive: true });
  fs.writeFileSync(path.join(fakeRun, "world_model.safetensors"), "not weights");
  fs.writeFileSync(path.join(fakeRun, "actions.json"), "{}");
  fs.writeFileSync(path.join(fakeRun, "text.model"), "x");
  const asking = await startStudio([data, "--world-model", fakeRun, "--exports", path.join(exportsDir, "ask")]);
  try {
    const page3 = await context.newPage();
    await page3.goto(asking.url);
    const state3 = () => page3.evaluate(() => window.studio && window.studio.state);
    const wait3 = async (pred, what) => {
      for (const t0 = Date.now(); ; await page3.waitForTimeout(50)) {
        const x = await state3();
        if (x && pred(x)) return x;
        if (Date.now() - t0 > 60000) fail("Ask: timed out waiting for " + what + "; last state " + JSON.stringify(x && { ...x, widgets: undefined }));
      }
    };
    const press = async (x, name) => {
      const r = x.widgets[name];
      await page3.mouse.move(r[0] + r[2] / 2, r[1] + r[3] / 2);
      await page3.mouse.down();
      await page3.waitForTimeout(60);
      await page3.mouse.up();
    };
    let s3 = await wait3((x) => x.width === 1280 && x.widgets.ask_input, "the Ask window's input");
    await press(s3, "ask_input");
    await page3.waitForTimeout(200);
    await page3.keyboard.type("How many cars are there?");
    await page3.waitForTimeout(300);
    s3 = await state3();
    await press(s3, "ask_button");
    await wait3((x) => x.widgets.ask_busy, "the busy indicator");
    s3 = await wait3((x) => x.widgets.ask_error && !x.widgets.ask_busy, "the failing occ ask's error in the panel");
    const errors = await page3.evaluate(() => window.studio.errors);
    const err = errors.find((e) => e.startsWith("occ ask failed"));
    if (!err) fail("Ask: no occ ask error reached the page: " + JSON.stringify(errors));
    if (asking.proc.exitCode !== null) fail("Ask: the studio exited after a failing occ ask");
    log("Ask: a failing occ ask child is shown in the panel: " + err);
    await page3.close();
  } catch (e) {
    console.error("ask studio stderr:\n" + asking.stderr.split("\n").slice(-20).join("\n"));
    throw e;
  } finally {
    await stopStudio(asking);
  }

  // Step 10c: a real (tiny) world model, trained here as tests/app/world_model_flow_test.cpp
  // trains one (built once, reused): the answer shown is `occ ask`'s for the frame on screen.
  const wmWork = path.join(work, "wm"), wmData = path.join(wmWork, "d"), wmRun3 = path.join(wmWork, "run3");
  if (!fs.existsSync(path.join(wmWork, "complete"))) {
    fs.rmSync(wmWork, { recursive: true, force: true });
    fs.mkdirSync(wmWork, { recursive: true });
    const occ = (a) => execFileSync(args.occ, a, { stdio: ["ignore", "ignore", "inherit"] });
    occ(["generate", "-o", wmData, "-n", "2", "--frames", "10", "--seed", "3", "--val-ratio", "0.5", "-q"]);
    occ(["tokenize", wmData, "-o", path.join(wmData, "tokens"), "-q"]);
    occ(["qa-generate", wmData, "--split", "train", "-o", path.join(wmData, "qa.json"), "-q"]);
    occ(["caption", wmData, "--truth", "-o", path.join(wmData, "captions.jsonl"), "-q"]);
    occ(["actions", "fit", wmData, "-o", path.join(wmData, "actions.json")]);
    occ(["train", "text-tokenizer", "--captions", path.join(wmData, "captions.jsonl"), "--questions",
         path.join(wmData, "qa.json"), "--vocab-size", "400", "-o", path.join(wmData, "text.model")]);
    // The flow test's one-layer decoder (its vocabulary: 400 text pieces, 512 codes, 2 x 256 bins).
    fs.writeFileSync(path.join(wmWork, "wm.json"), JSON.stringify({ name: "wm-e2e", vocab_size: 2058,
      dim: 32, layers: 1, heads: 2, kv_heads: 1, ffn_dim: 64, max_positions: 16384, init_std: 0.02,
      scene_tokens_x: 25, scene_tokens_y: 25, attention_chunk: 512,
      vocab: { text_tokens: 400, scene_begin: 400, scene_codes: 512, action_begin: 912, action_bins: 512,
               bos: 1, eos: 2, occ_begin: 1424, occ_end: 1425, act_begin: 1426, act_end: 1427, query_begin: 1433 } }));
    occ(["train", "world-model", wmData, "-o", path.join(wmWork, "run"), "--stage", "pretrain", "--config",
         path.join(wmWork, "wm.json"), "--actions", path.join(wmData, "actions.json"), "--text-tokenizer",
         path.join(wmData, "text.model"), "--history", "2", "--steps", "2", "--warmup", "1", "--val-every", "100", "-q"]);
    occ(["train", "world-model", wmData, "-o", wmRun3, "--stage", "instruct", "--from", path.join(wmWork, "run"),
         "--questions", path.join(wmData, "qa.json"), "--steps", "2", "-q"]);
    fs.writeFileSync(path.join(wmWork, "complete"), "ok\n");
  }
  const answering = await startStudio([wmData, "--world-model", wmRun3, "--exports", path.join(exportsDir, "wm")]);
  try {
    const page4 = await context.newPage();
    await page4.goto(answering.url);
    const state4 = () => page4.evaluate(() => window.studio && window.studio.state);
    const wait4 = async (pred, what) => {
      for (const t0 = Date.now(); ; await page4.waitForTimeout(50)) {
        const x = await state4();
        if (x && pred(x)) return x;
        if (Date.now() - t0 > 90000) fail("Ask (real model): timed out waiting for " + what + "; last state " + JSON.stringify(x && { ...x, widgets: undefined }));
      }
    };
    let s4 = await wait4((x) => x.width === 1280 && x.widgets.ask_input, "the Ask window's input");
    await page4.keyboard.press("ArrowRight");
    s4 = await wait4((x) => x.frame === 1, "frame 1");
    const r = s4.widgets.ask_input;
    await page4.mouse.move(r[0] + r[2] / 2, r[1] + r[3] / 2);
    await page4.mouse.down();
    await page4.waitForTimeout(60);
    await page4.mouse.up();
    await page4.waitForTimeout(200);
    await page4.keyboard.type("How many cars are there?");
    await page4.keyboard.press("Enter");
    s4 = await wait4((x) => x.ask && !x.ask.busy && (x.ask.answer || x.ask.error), "the world model's answer");
    if (s4.ask.error) fail("Ask (real model): " + s4.ask.error);
    if (s4.ask.question !== "How many cars are there?" || s4.ask.where !== s4.scene_name + ", frame 1")
      fail("Ask (real model): asked the wrong thing: " + JSON.stringify(s4.ask));
    if (!s4.widgets.ask_answer) fail("Ask (real model): the panel shows no answer");
    const cli = execFileSync(args.occ, ["ask", wmData + ":" + s4.scene_name + ":1", "How many cars are there?", "-w",
                                        path.join(wmRun3, "world_model.safetensors")], { encoding: "utf8" }).trim();
    if (cli !== s4.ask.answer) fail("Ask (real model): the panel says " + JSON.stringify(s4.ask.answer) + ", occ ask " + JSON.stringify(cli));
    await page4.screenshot({ path: path.join(shots, "studio-ask.png") });
    log("Ask (real model): " + s4.ask.where + ": " + JSON.stringify(s4.ask.answer) + " (= occ ask)");
    await page4.close();
  } catch (e) {
    console.error("world-model studio stderr:\n" + answering.stderr.split("\n").slice(-20).join("\n"));
    throw e;
  } finally {
    await stopStudio(answering);
  }

  // Step 11: a single labels.npz someone sent (the real Occ3D frame): its own studio, one truth
  // viewport, and its PNG export is `occ render` of that file.
  const realFrame = path.resolve(args.real || path.join(here, "..", "..", "..", "..", "shared", "data", "occ3d_sample", "labels.npz"));
  if (!fs.existsSync(realFrame)) fail("no real frame at " + realFrame + " (--real PATH)");
  const single = await startStudio([realFrame, "--exports", path.join(exportsDir, "single")]);
  try {
    const page2 = await context.newPage();
    await page2.goto(single.url);
    const state2 = () => page2.evaluate(() => window.studio && window.studio.state);
    let s2;
    for (const t0 = Date.now(); ; await page2.waitForTimeout(50)) {
      s2 = await state2();
      if (s2 && s2.width === 1280 && s2.panels === 1 && s2.frames === 1) break;
      if (Date.now() - t0 > 30000) fail("the single labels.npz studio shows no one-panel frame; last state " + JSON.stringify(s2 && { ...s2, widgets: undefined }));
    }
    await page2.screenshot({ path: path.join(shots, "studio-single-frame.png") });
    const p = s2.widgets.export_png;
    const dl = page2.waitForEvent("download", { timeout: 60000 });
    await page2.mouse.move(p[0] + p[2] / 2, p[1] + p[3] / 2);
    await page2.mouse.down();
    await page2.waitForTimeout(60);
    await page2.mouse.up();
    const d2 = await dl;
    const singlePng = path.join(work, "downloaded-single-" + d2.suggestedFilename());
    await d2.saveAs(singlePng);
    const bytes = fs.readFileSync(singlePng);
    if (bytes.toString("latin1", 1, 4) !== "PNG") fail("the single frame's download is not a PNG: " + singlePng);
    if (Math.abs(bytes.readUInt32BE(16) - s2.widgets.viewport_0[2]) > 2)
      fail("the single frame's PNG is " + bytes.readUInt32BE(16) + " wide, its viewport " + s2.widgets.viewport_0[2]);
    const m2 = (await page2.evaluate(() => window.studio.downloads)).slice(-1)[0];
    if (!(m2.command || "").startsWith("occ render " + realFrame + " "))
      fail("the single frame's PNG names no occ render of " + realFrame + ": " + m2.command);
    log("single labels.npz: scene " + s2.scene_name + ", one panel; downloaded " + d2.suggestedFilename());
    await page2.close();
  } catch (e) {
    console.error("single-frame studio stderr:\n" + single.stderr.split("\n").slice(-20).join("\n"));
    throw e;
  } finally {
    await stopStudio(single);
  }

  log("PASS");
} catch (e) {
  if (!process.exitCode) { console.error("studio e2e: FAIL: " + e.message); process.exitCode = 1; }
  console.error("studio stderr:\n" + main.stderr.split("\n").slice(-30).join("\n"));
} finally {
  if (browser) await browser.close().catch(() => {});
  await stopStudio(main);
}
