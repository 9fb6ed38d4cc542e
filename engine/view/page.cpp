#include "engine/view/page.hpp"

namespace headtrack::engine::view {

namespace {

constexpr std::string_view kPage = R"PAGE(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>headtrack view</title>
<style>
  body { margin: 0; background: rgb(22,24,28); color: rgb(220,222,226); font: 13px/1.35 sans-serif; }
  header { padding: 6px 10px; background: rgb(34,37,43); display: flex; gap: 16px; align-items: baseline; }
  header h1 { font-size: 15px; margin: 0; }
  #badge { padding: 1px 8px; border-radius: 3px; font-weight: bold; background: rgb(90,90,90); }
  #badge.track { background: rgb(30,130,60); } #badge.recognize { background: rgb(150,110,20); }
  #badge.lost { background: rgb(150,40,40); }
  main { display: flex; flex-wrap: wrap; gap: 10px; padding: 10px; }
  figure { margin: 0; } figcaption { color: rgb(160,164,170); padding-top: 2px; }
  canvas.cam { display: block; image-rendering: pixelated; }
  #left { border: 2px solid rgb(70,90,140); } #right { border: 2px solid rgb(70,140,90); }
  .panel { background: rgb(34,37,43); padding: 8px; border-radius: 4px; }
  .plots canvas { background: rgb(28,30,35); display: block; margin-bottom: 4px; }
  table { border-collapse: collapse; } td, th { padding: 1px 8px; text-align: right; }
  th:first-child, td:first-child { text-align: left; }
  #conf { position: relative; width: 260px; height: 14px; background: rgb(50,54,60); margin: 4px 0; }
  #confbar { position: absolute; left: 0; top: 0; bottom: 0; background: rgb(80,160,220); }
  .mark { position: absolute; top: -3px; bottom: -3px; width: 2px; }
  #review { width: 100%; display: none; gap: 10px; align-items: center; }
  #slider { flex: 1; }
  .key span { display: inline-block; width: 10px; height: 10px; margin: 0 4px 0 10px; }
  #trainpanel { display: none; min-width: 320px; }
  .prog { position: relative; width: 320px; height: 16px; background: rgb(50,54,60); margin: 4px 0 8px; }
  .prog div { position: absolute; left: 0; top: 0; bottom: 0; background: rgb(80,160,220); }
  #badge.recording { background: rgb(170,40,40); } #badge.training { background: rgb(30,110,160); }
  #badge.done { background: rgb(30,130,60); }
</style>
</head>
<body>
<header><h1>headtrack</h1><span id="badge">-</span><span id="source"></span><span id="line"></span></header>
<main>
  <div id="review"><button id="play">play</button><input id="slider" type="range" min="0" value="0">
    <span id="frameno"></span></div>
  <figure><canvas id="left" class="cam" width="320" height="240"></canvas><figcaption id="lcap">left</figcaption></figure>
  <figure><canvas id="right" class="cam" width="320" height="240"></canvas><figcaption id="rcap">right</figcaption></figure>
  <div class="panel" id="status">
    <div>mode <b id="mode">-</b>, side <b id="side">-</b>, level <b id="level">-</b>, frame <b id="frame">-</b></div>
    <div>confidence <b id="confv">-</b> % (0 % a perfect match)</div>
    <div id="conf"><div id="confbar"></div><div class="mark" id="mrec" style="background:rgb(255,200,0)"></div>
      <div class="mark" id="mdet" style="background:rgb(255,80,80)"></div></div>
    <div class="key"><span style="background:rgb(255,200,0)"></span>recognition <b id="trec"></b> %
      <span style="background:rgb(255,80,80)"></span>detection <b id="tdet"></b> %</div>
    <div>position <b id="pos">-</b> mm</div>
    <div class="key"><span style="background:#00ff00"></span>face window<span style="background:#ffff00"></span>ellipse
      <span style="background:#00ffff"></span>stereo partner<span style="background:#ff8800"></span>search
      <span id="truthkey" style="background:#ff00ff;display:none"></span></div>
    <div id="counts"></div>
    <table id="latency"></table>
  </div>
  <div class="panel" id="trainpanel">
    <div>training <b id="tphase">-</b></div>
    <div id="tcount"></div><div id="tmsg"></div>
    <div>recorded <b id="trecorded">-</b></div><div class="prog"><div id="precbar"></div></div>
    <div>trained <b id="ttrain">-</b></div><div class="prog"><div id="ptrainbar"></div></div>
    <div class="key"><span style="background:#00ff00"></span>face window<span style="background:#ffff00"></span>ellipse
      (the seed of training while recording; the face the training follows while training)</div>
  </div>
  <div class="panel plots"><div>top view (x, z)</div><canvas id="top" width="300" height="260"></canvas>
    <div>side view (z, y)</div><canvas id="sidev" width="300" height="200"></canvas></div>
</main>
<script>
"use strict";
const $ = (id) => document.getElementById(id);
let info = null, shown = -1, playing = false, want = 0, busy = false;

function loadImage(url) {
  return new Promise((ok, fail) => { const i = new Image(); i.onload = () => ok(i); i.onerror = fail; i.src = url; });
}
// Over loopback the images come uncompressed (BMP: nearly free for the tracker's machine to make); from
// another machine as JPEG (a tenth of the bytes, encoded by the server when asked).
const imageType = /^(127\.[0-9.]+|localhost|\[::1\])$/.test(location.hostname) ? "bmp" : "jpg";
function loadCameras(k) {
  return Promise.all(["left", "right"].map((side) => loadImage(`/api/${side}.${imageType}?frame=${k}`)));
}

function box(ctx, r, colour, width, dash) {
  if (!r) return;
  ctx.save(); ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.setLineDash(dash || []);
  ctx.strokeRect(Math.round(r[0]), Math.round(r[1]), Math.round(r[0] + r[2]) - Math.round(r[0]),
                 Math.round(r[1] + r[3]) - Math.round(r[1]));
  ctx.restore();
}

function ellipse(ctx, r, colour) {
  if (!r) return;
  ctx.save(); ctx.strokeStyle = colour; ctx.lineWidth = 1; ctx.beginPath();
  ctx.ellipse(r[0] + r[2] / 2, r[1] + r[3] / 2, r[2] / 2, r[3] / 2, 0, 0, 2 * Math.PI); ctx.stroke(); ctx.restore();
}

function drawCamera(canvas, img, s, isTracked, isPartner, truthBox) {
  const ctx = canvas.getContext("2d");
  // A live image reduced for the page (wider than the view's max_image_width) is drawn at the frame's
  // size, where the windows are.
  const reduced = info.image && img.naturalWidth < info.image[0];
  const W = reduced ? info.image[0] : img.naturalWidth, H = reduced ? info.image[1] : img.naturalHeight;
  if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
  ctx.drawImage(img, 0, 0, W, H);
  if (truthBox) box(ctx, truthBox, "#ff00ff", 2, [4, 3]);
  if (isTracked) {
    box(ctx, s.search_box, "#ff8800", 1, [6, 4]);
    ellipse(ctx, s.face_box, "#ffff00");
    box(ctx, s.face_box, "#00ff00", 2);
  }
  if (isPartner) box(ctx, s.partner_box, "#00ffff", 2);
}

function fmt(v, d) { return v === null || v === undefined || v < 0 ? "-" : v.toFixed(d); }

// The rig's shared view and the trail, seen from above (x, z) or from the side (z, y).
function plot(canvas, s, topView) {
  const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height, r = info.rig;
  ctx.clearRect(0, 0, W, H);
  const zmax = r.max_depth_mm > 0 ? Math.min(r.max_depth_mm, 3000) : 2000, pad = 14;
  const half = topView ? info.image[0] : info.image[1], c = topView ? r.cx : r.cy;
  const lo = -c / r.focal_px, hi = (half - c) / r.focal_px;  // the field of view, as x / z
  const span = Math.max(Math.abs(lo), Math.abs(hi)) * zmax + r.baseline_mm;
  let X, Y;
  if (topView) {  // x across, z up from the cameras at the bottom
    X = (x) => W / 2 + (x - r.baseline_mm / 2) / span * (W / 2 - pad);
    Y = (z) => H - pad - z / zmax * (H - 2 * pad);
  } else {  // z across from the cameras at the left, y down
    X = (z) => pad + z / zmax * (W - 2 * pad);
    Y = (y) => H / 2 + y / span * (H / 2 - pad);
  }
  const P = (a, z) => topView ? [X(a), Y(z)] : [X(z), Y(a)];
  const zs = [Math.max(r.min_depth_mm, 1), zmax];
  // Each camera's field of view, and the shared one (where both see) filled.
  const cams = topView ? [0, r.baseline_mm] : [0];
  ctx.strokeStyle = "rgb(90,95,105)"; ctx.lineWidth = 1;
  for (const o of cams) {
    for (const t of [lo, hi]) { ctx.beginPath(); ctx.moveTo(...P(o, 0)); ctx.lineTo(...P(o + t * zmax, zmax)); ctx.stroke(); }
  }
  const oL = topView ? r.baseline_mm : 0;  // the shared view: the right camera's left edge, the left's right edge
  ctx.fillStyle = "rgba(80,160,220,0.15)"; ctx.beginPath();
  ctx.moveTo(...P(oL + lo * zs[0], zs[0])); ctx.lineTo(...P(hi * zs[0], zs[0]));
  ctx.lineTo(...P(hi * zs[1], zs[1])); ctx.lineTo(...P(oL + lo * zs[1], zs[1])); ctx.closePath(); ctx.fill();
  ctx.fillStyle = "rgb(200,200,200)";
  for (const o of cams) { const p = P(o, 0); ctx.fillRect(p[0] - 3, p[1] - 3, 6, 6); }
  ctx.fillText(topView ? "x" : "z", W - 12, H - 3);
  // The trail of the last seconds, then the current position.
  const pts = s.trail || [];
  ctx.strokeStyle = "rgba(0,255,0,0.6)"; ctx.beginPath();
  pts.forEach((q, i) => { const p = P(topView ? q[0] : q[1], q[2]); if (i) ctx.lineTo(...p); else ctx.moveTo(...p); });
  ctx.stroke();
  if (s.position) {
    const p = P(topView ? s.position[0] : s.position[1], s.position[2]);
    ctx.fillStyle = "#00ff00"; ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 2 * Math.PI); ctx.fill();
  }
  if (s.truth_position) {
    const p = P(topView ? s.truth_position[0] : s.truth_position[1], s.truth_position[2]);
    ctx.strokeStyle = "#ff00ff"; ctx.beginPath(); ctx.arc(p[0], p[1], 6, 0, 2 * Math.PI); ctx.stroke();
  }
}

function panels(s) {
  const badge = $("badge");
  badge.textContent = s.mode + (s.located ? "" : " (no face)");
  badge.className = s.mode === "track" ? "track" : s.located ? "recognize" : "lost";
  $("mode").textContent = s.mode; $("side").textContent = s.side;
  $("level").textContent = s.level < 0 ? "-" : s.level; $("frame").textContent = s.frame;
  $("confv").textContent = s.located ? s.confidence.toFixed(2) : "-";
  const scale = Math.max(20, info.thresholds.detection * 2);
  $("confbar").style.width = (s.located ? Math.min(1, s.confidence / scale) * 100 : 0) + "%";
  $("mrec").style.left = (info.thresholds.recognition / scale * 100) + "%";
  $("mdet").style.left = (info.thresholds.detection / scale * 100) + "%";
  $("trec").textContent = info.thresholds.recognition; $("tdet").textContent = info.thresholds.detection;
  $("pos").textContent = s.position ? s.position.map((v) => v.toFixed(0)).join(", ") : "-";
  $("lcap").textContent = "left" + (s.side === "left" ? " (tracked)" : s.side === "right" ? " (stereo partner)" : "");
  $("rcap").textContent = "right" + (s.side === "right" ? " (tracked)" : s.side === "left" ? " (stereo partner)" : "");
  let c = "";
  if (s.counts) {
    const d = Object.entries(s.counts.dropped_by_reason).map(([k, v]) => k + " " + v).join(", ");
    c = `frames ${s.counts.frames}, face located ${s.counts.located}, tracking ${s.counts.tracking}, ` +
        `dropped ${s.counts.dropped} (${d})<br>out ${fmt(s.rate_fps, 1)} fps` +
        (info.cameras ? `, cameras ${fmt(s.camera_fps, 1)} fps` : "") + (s.finished ? " &mdash; run ended" : "");
  } else if (s.truth_box !== undefined) {
    c = s.truth_box ? "truth: the simulator's face window (magenta, dashed)" : "truth: face not visible";
  }
  $("counts").innerHTML = c;
  let t = "";
  if (s.latency) {
    t = `<tr><th>last ${s.latency.window_s} s (${s.latency.frames} frames)</th><th>p50 &micro;s</th><th>p99 &micro;s</th></tr>`;
    for (const st of s.latency.stages) t += `<tr><td>${st.name}</td><td>${fmt(st.p50_us, 0)}</td><td>${fmt(st.p99_us, 0)}</td></tr>`;
    t += `<tr><td><b>end to end</b></td><td>${fmt(s.latency.end_to_end.p50_us, 0)}</td><td>${fmt(s.latency.end_to_end.p99_us, 0)}</td></tr>`;
  }
  $("latency").innerHTML = t;
}

async function show(key) {
  const q = key < 0 ? "" : "?frame=" + key;
  const r = await fetch("/api/state" + q, { cache: "no-store" });
  if (!r.ok) return null;
  const s = await r.json();
  const k = info.mode === "live" ? s.seq : s.frame;
  if (info.mode === "live" && k === shown) return s;
  const [l, rr] = await loadCameras(k);
  drawCamera($("left"), l, s, s.side === "left", s.side === "right", s.truth_boxes ? s.truth_boxes[0] : null);
  drawCamera($("right"), rr, s, s.side === "right", s.side === "left", s.truth_boxes ? s.truth_boxes[1] : null);
  panels(s);
  plot($("top"), s, true); plot($("sidev"), s, false);
  shown = k;
  document.body.dataset.frame = s.frame;
  return s;
}

async function live() {
  let next = 33;
  try {
    const s = await show(-1);
    $("line").textContent = s ? "" : "waiting for the first frame";
    if (s && s.finished) next = 1000;  // the run has ended: its last frame stays, a poll a second
  } catch (e) {
    $("line").textContent = "no answer from headtrack (" + e + ")";
  }
  setTimeout(live, next);
}

async function review() {
  if (busy) return;
  busy = true;
  try { await show(want); } catch (e) { $("line").textContent = "" + e; }
  busy = false;
  $("frameno").textContent = `frame ${shown + 1} / ${info.frames}`;
  if (shown !== want) review();
}

function step() {
  if (!playing) return;
  if (want + 1 >= info.frames) { playing = false; $("play").textContent = "play"; return; }
  want = shown + Math.max(1, Math.round(info.fps / 30)); if (want >= info.frames) want = info.frames - 1;
  $("slider").value = want;
  review().then(() => setTimeout(step, Math.max(1, 1000 / Math.min(info.fps || 30, 30))));
}

// Training (`train --view`): the frames being recorded or trained on, the ellipse, the progress.
async function training() {
  let next = 100;
  try {
    const r = await fetch("/api/state", { cache: "no-store" });
    if (r.ok) {
      const s = await r.json(), t = s.training;
      if (s.seq !== shown) {
        const [l, rr] = await loadCameras(s.seq);
        for (const [c, img, b] of [[$("left"), l, s.left_box], [$("right"), rr, s.right_box]]) {
          drawCamera(c, img, { face_box: b }, !!b, false, null);
        }
        shown = s.seq;
      }
      const badge = $("badge");
      badge.textContent = t.phase; badge.className = t.phase === "failed" ? "lost" : t.phase;
      $("tphase").textContent = t.phase + (t.step ? " (" + t.step + ")" : "");
      $("tcount").textContent = t.phase === "countdown" && t.countdown_s !== null ?
          "recording starts in " + t.countdown_s.toFixed(1) + " s: keep your face in the ellipse, then move slowly" :
          t.phase === "recording" ? "move your head slowly through the poses you will use" : "";
      $("tmsg").textContent = t.message;
      $("trecorded").textContent = info.cameras ? `${t.recorded} / ${t.frames} frames` : "(a recording)";
      $("precbar").style.width = (info.cameras && t.frames ? Math.min(1, t.recorded / t.frames) * 100 : 0) + "%";
      $("ttrain").textContent = `${t.trained} / ${t.frames} frames` + (t.step && t.step !== "frames" ? ", " + t.step : "");
      const banks = t.step === "left banks" ? 0.05 : t.step === "right banks" || t.phase === "done" ? 0.1 : 0;
      $("ptrainbar").style.width = (t.frames ? (0.9 * Math.min(1, t.trained / t.frames) + banks) * 100 : 0) + "%";
      document.body.dataset.phase = t.phase; document.body.dataset.frame = s.seq;
      $("line").textContent = "";
      // A session that has ended changes no more: a poll a second (the page of a loaded machine's
      // headtrack, whose server threads run at nice 19, is not kept busy by its own polls).
      if (t.phase === "done" || t.phase === "failed") next = 1000;
    } else {
      $("line").textContent = "waiting for the cameras";
    }
  } catch (e) {
    $("line").textContent = "no answer from headtrack (" + e + ")";
  }
  setTimeout(training, next);
}

async function main() {
  info = await (await fetch("/api/info")).json();
  if (info.mode === "train") {
    $("source").textContent = info.source + (info.user ? " \u2014 training " + info.user : "");
    $("status").style.display = "none"; document.querySelector(".plots").style.display = "none";
    $("trainpanel").style.display = "block";
    training();
    return;
  }
  $("source").textContent = info.source + (info.user ? " \u2014 user " + info.user : "");
  if (info.truth) { $("truthkey").style.display = ""; $("truthkey").insertAdjacentText("afterend", "truth"); }
  if (info.mode === "review") {
    $("review").style.display = "flex";
    $("slider").max = info.frames - 1;
    $("slider").addEventListener("input", () => { want = +$("slider").value; review(); });
    $("play").addEventListener("click", () => {
      playing = !playing; $("play").textContent = playing ? "pause" : "play";
      if (playing && shown + 1 >= info.frames) want = 0;
      step();
    });
    const hash = +(location.hash.slice(1) || 0);
    want = Math.min(Math.max(0, hash), info.frames - 1); $("slider").value = want;
    review();
  } else {
    live();
  }
}
main();
</script>
</body>
</html>
)PAGE";

}  // namespace

std::string_view page_html() {
  return kPage;
}

}  // namespace headtrack::engine::view
