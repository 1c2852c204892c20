// tests/studio_browser.mjs BUILD TMP BVH CHROMIUM - the studio page in
// headless Chromium, driven by the DevTools protocol (a small WebSocket
// client here: no npm package, node 18 is enough): the page served from BUILD/studio by a local server, the BVH
// opened through its file picker, the camera typed, joints clicked with real
// mouse events; the page's saved keyframe must equal `invanim fit`'s for the
// same clicks (its points text), one point dragged with the fit following
// (the time of each fit measured); the shot assessment page with a
// tests/previs script (its report, findings and monitor against invanim
// previs, a table edit, the script saved by a real download); screenshots
// into BUILD/studio/screenshots.
// Last line: N passed, N failed.
import { spawn, execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import crypto from 'node:crypto';
import http from 'node:http';
import path from 'node:path';

const [B, TMP, BVH, CHROMIUM] = process.argv.slice(2);
const INV = path.join(B, 'invanim');
const ROOT = path.resolve(B, 'studio');
const SHOTS = path.join(ROOT, 'screenshots');
let passed = 0, failed = 0;
const ok = (c, what) => { if (c) passed++; else { failed++; console.log(`FAIL ${what}`); } };
// wall-clock targets: asserted only in make bench-studio (IA_STUDIO_TIMING=1);
// make test-studio reports them, as timed tests on a shared machine are not tests
const TIMING = process.env.IA_STUDIO_TIMING === '1';
function timed(cond, msg) {
  if (TIMING) ok(cond, msg);
  else console.log(`studio browser: measured (asserted by make bench-studio): ${msg}${cond ? '' : ' (over the target)'}`);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A WebSocket client (RFC 6455, text frames) over node:http, for node
// without a global WebSocket (Debian 12's node 18): enough for DevTools.
function wsConnect(wsUrl, onText) {
  return new Promise((resolve, reject) => {
    const u = new URL(wsUrl);
    const req = http.request({ host: u.hostname, port: u.port, path: u.pathname, headers: {
      Connection: 'Upgrade', Upgrade: 'websocket', 'Sec-WebSocket-Version': '13',
      'Sec-WebSocket-Key': crypto.randomBytes(16).toString('base64') } });
    req.on('error', reject);
    req.on('upgrade', (res, sock, head) => {
      let buf = head, parts = [];
      sock.on('data', (d) => {
        buf = Buffer.concat([buf, d]);
        for (;;) {
          if (buf.length < 2) return;
          const fin = buf[0] & 0x80, op = buf[0] & 15;
          let len = buf[1] & 127, at = 2;
          if (len === 126) { if (buf.length < 4) return; len = buf.readUInt16BE(2); at = 4; }
          else if (len === 127) { if (buf.length < 10) return; len = Number(buf.readBigUInt64BE(2)); at = 10; }
          if (buf.length < at + len) return;
          const payload = buf.subarray(at, at + len);
          buf = buf.subarray(at + len);
          if (op === 1 || op === 0) {
            parts.push(payload);
            if (fin) { onText(Buffer.concat(parts).toString('utf8')); parts = []; }
          }
        }
      });
      resolve({
        send(text) {
          const p = Buffer.from(text, 'utf8'), mask = crypto.randomBytes(4);
          const h = p.length < 126 ? Buffer.from([0x81, 0x80 | p.length])
            : p.length < 65536 ? Buffer.from([0x81, 0x80 | 126, p.length >> 8, p.length & 255])
              : (() => { const b = Buffer.alloc(10); b[0] = 0x81; b[1] = 0x80 | 127; b.writeBigUInt64BE(BigInt(p.length), 2); return b; })();
          for (let i = 0; i < p.length; i++) p[i] ^= mask[i & 3];
          sock.write(Buffer.concat([h, mask, p]));
        },
        close() { sock.destroy(); },
      });
    });
    req.end();
  });
}

// ---- a static server for the page ----
const types = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.png': 'image/png' };
const server = http.createServer((req, res) => {
  const p = path.join(ROOT, path.normalize(decodeURIComponent(req.url.split('?')[0])).replace(/^(\.\.[/\\])+/, ''));
  fs.readFile(p, (err, data) => {
    if (err) { res.writeHead(404); res.end(); return; }
    res.writeHead(200, { 'Content-Type': types[path.extname(p)] || 'application/octet-stream' });
    res.end(data);
  });
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const url = `http://127.0.0.1:${server.address().port}/index.html`;

// ---- Chromium ----
const chrome = spawn(CHROMIUM, ['--headless=new', '--no-sandbox', '--disable-gpu', '--no-first-run', '--remote-debugging-port=0',
  `--user-data-dir=${path.join(TMP, 'chrome')}`, '--window-size=1200,900', 'about:blank'], { stdio: ['ignore', 'ignore', 'pipe'] });
let done = false;
const finish = (code) => {
  if (done) return;
  done = true;
  try { chrome.kill(); } catch { /* gone */ }
  server.close();
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(code);
};
setTimeout(() => { console.log('FAIL browser test: timed out'); failed++; finish(1); }, 300000).unref(); // 30 s on this machine under load
const wsBrowser = await new Promise((resolve, reject) => {
  let err = '';
  chrome.stderr.on('data', (d) => {
    err += d;
    const m = /DevTools listening on (ws:\/\/\S+)/.exec(err);
    if (m) resolve(m[1]);
  });
  chrome.on('exit', (c) => reject(new Error(`chromium exited ${c}: ${err}`)));
});
const port = new URL(wsBrowser).port;
const targets = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json();
const page = targets.find((t) => t.type === 'page');
let seq = 0;
const pending = new Map();
const events = [];
const ws = await wsConnect(page.webSocketDebuggerUrl, (text) => {
  const m = JSON.parse(text);
  if (m.id && pending.has(m.id)) { pending.get(m.id)(m); pending.delete(m.id); } else events.push(m);
});
const send = (method, params = {}) => new Promise((resolve, reject) => {
  const id = ++seq;
  pending.set(id, (m) => (m.error ? reject(new Error(`${method}: ${m.error.message}`)) : resolve(m.result)));
  ws.send(JSON.stringify({ id, method, params }));
});
const evaluate = async (expr) => {
  const r = await send('Runtime.evaluate', { expression: expr, awaitPromise: true, returnByValue: true });
  if (r.exceptionDetails) throw new Error(`${expr}: ${r.exceptionDetails.exception?.description || r.exceptionDetails.text}`);
  return r.result.value;
};
const waitFor = async (expr, what, ms = 20000) => {
  const t = Date.now();
  while (Date.now() - t < ms) {
    try { if (await evaluate(expr)) return true; } catch { /* not yet */ }
    await sleep(50);
  }
  throw new Error(`timed out waiting for ${what}`);
};
const shot = async (name) => {
  const r = await send('Page.captureScreenshot', { format: 'png' });
  fs.mkdirSync(SHOTS, { recursive: true });
  fs.writeFileSync(path.join(SHOTS, name), Buffer.from(r.data, 'base64'));
};
const mouse = (type, x, y, modifiers = 0) => send('Input.dispatchMouseEvent', { type, x, y, modifiers, button: 'left', buttons: type === 'mouseReleased' ? 0 : 1, clickCount: 1 });

let videoSummary = 'no browser-decoded video';
try {
  await send('Page.enable');
  await send('Runtime.enable');
  await send('Emulation.setDeviceMetricsOverride', { width: 1200, height: 900, deviceScaleFactor: 1, mobile: false });
  // the first load starts the browser's renderer; the second (cache
  // disabled) is the one measured: navigation start to the first frame drawn
  await send('Page.navigate', { url });
  await waitFor('window.studio && window.studio.drawn > 0', 'the page and its first frame');
  const coldMs = Math.round(await evaluate('window.studio.firstFrameMs'));
  await send('Network.enable');
  await send('Network.setCacheDisabled', { cacheDisabled: true });
  const t0 = Date.now();
  await send('Page.navigate', { url: url + '?again' });
  await waitFor("window.studio && window.studio.drawn > 0 && location.search === '?again'", 'the page loaded again');
  const wallMs = Date.now() - t0;
  const loadMs = Math.round(await evaluate('window.studio.firstFrameMs'));
  const errs = events.filter((e) => e.method === 'Runtime.exceptionThrown');
  ok(errs.length === 0, `page loads without exceptions: ${JSON.stringify(errs.slice(0, 1))}`);
  timed(loadMs < 1000, `page load to first frame drawn under 1 s: ${loadMs} ms from navigation start (${wallMs} ms through the protocol)`);
  await shot('0-empty.png');

  // open the BVH through the file picker
  const doc = await send('DOM.getDocument');
  const input = await send('DOM.querySelector', { nodeId: doc.root.nodeId, selector: '#bvhFile' });
  await send('DOM.setFileInputFiles', { nodeId: input.nodeId, files: [path.resolve(BVH)] });
  await waitFor("document.getElementById('joints').options.length > 0", 'the joint list');
  const cam = execFileSync(INV, ['camera', BVH]).toString().trim();
  const N = 30;
  await evaluate(`(() => { const c = document.getElementById('camera'); c.value = ${JSON.stringify(cam)};
    c.dispatchEvent(new Event('change')); const f = document.getElementById('frame'); f.value = ${N};
    f.dispatchEvent(new Event('change')); document.getElementById('live').checked = false; return 1; })()`);
  await shot('1-frame.png');
  ok(await evaluate("document.getElementById('msg').textContent === ''"), 'the frame renders without an error');
  // the joints to click: frame N's projection (invanim project), spread apart
  const proj = execFileSync(INV, ['project', BVH, '--camera', cam, '--frame', String(N)]).toString().trim().split('\n')
    .map((l) => { const f = l.split(' '); return { name: f.slice(0, -2).join(' '), x: Number(f.at(-2)), y: Number(f.at(-1)) }; });
  const chosen = [];
  for (const p of proj)
    if (chosen.every((q) => Math.hypot(q.x - p.x, q.y - p.y) > 10)) chosen.push(p);
  const rect = await evaluate("(() => { const r = document.getElementById('view').getBoundingClientRect(); return [r.left, r.top]; })()");
  for (const p of chosen) {
    await evaluate(`(() => { document.getElementById('joints').value = ${JSON.stringify(p.name)}; return 1; })()`);
    const x = rect[0] + Math.round(p.x), y = rect[1] + Math.round(p.y);
    await mouse('mousePressed', x, y);
    await mouse('mouseReleased', x, y);
  }
  const ptsText = await evaluate("document.getElementById('points').value");
  ok(ptsText.trim().split('\n').length === chosen.length, `${chosen.length} clicks give ${chosen.length} points: ${ptsText.slice(0, 200)}`);
  await evaluate("(() => { document.getElementById('fit').click(); document.getElementById('save').click(); return 1; })()");
  const kfs = await evaluate("document.getElementById('kfs').value");
  const pp = path.join(TMP, 'browser_points.txt'), kp = path.join(TMP, 'browser_kf.txt');
  fs.writeFileSync(pp, ptsText);
  const r = spawnSync(INV, ['fit', '--skeleton', BVH, '--camera', cam, '--points', pp, '--frame', String(N), '-o', kp], { encoding: 'utf8' });
  const want = r.status === 0 ? fs.readFileSync(kp, 'utf8') : `exit ${r.status} ${r.stderr}`;
  ok(kfs === want, `the saved keyframe equals invanim fit's for the same clicks: cli '${want.slice(0, 90)}' page '${kfs.slice(0, 90)}'`);
  ok(kfs.startsWith(`${N} `), `the keyframe carries frame index ${N}`);
  await shot('2-fitted.png');

  // drag the first point with the fit following each move
  await evaluate("(() => { document.getElementById('live').checked = true; window.studio.timings.length = 0; return 1; })()");
  const p0 = chosen[0];
  let x = rect[0] + Math.round(p0.x), y = rect[1] + Math.round(p0.y);
  await mouse('mousePressed', x, y);
  for (let k = 0; k < 10; k++) { x += 1; y += 1; await mouse('mouseMoved', x, y); }
  await mouse('mouseReleased', x, y);
  const timings = await evaluate('window.studio.timings.slice()');
  const live = timings.filter((t) => t.live).map((t) => t.ms).sort((a, b) => a - b);
  const liveFit = timings.filter((t) => t.live).map((t) => t.fitMs).sort((a, b) => a - b);
  const full = timings.filter((t) => !t.live).map((t) => t.ms);
  ok(live.length === 10 && full.length === 1, `10 drag moves, 10 previews and the fit on release: ${live.length} + ${full.length}`);
  const after = await evaluate("document.getElementById('kf').value");
  ok(/^30 /.test(after) && after.trim() !== kfs.trim(), `the fit followed the drag (a different keyframe): '${after.slice(0, 60)}'`);
  // the fit on release is the CLI's for the dragged points
  const pts2 = await evaluate("document.getElementById('points').value");
  fs.writeFileSync(pp, pts2);
  const r2 = spawnSync(INV, ['fit', '--skeleton', BVH, '--camera', cam, '--points', pp, '--frame', String(N), '-o', kp], { encoding: 'utf8' });
  ok(r2.status === 0 && fs.readFileSync(kp, 'utf8') === after, 'the fit on release equals invanim fit\'s');
  const sorted = live;
  // one action flips a limb in depth; the fit from there is invanim fit --init's
  await evaluate(`(() => { document.getElementById('joints').value = 'LeftForeArm'; document.getElementById('flip').click(); return 1; })()`);
  const initLine = await evaluate("document.getElementById('init').value");
  const afterFlip = await evaluate("document.getElementById('kf').value");
  const ip = path.join(TMP, 'browser_init.txt');
  fs.writeFileSync(ip, initLine);
  const r3 = spawnSync(INV, ['fit', '--skeleton', BVH, '--camera', cam, '--points', pp, '--init', ip, '--frame', String(N), '-o', kp], { encoding: 'utf8' });
  ok(initLine.startsWith(`${N} `) && r3.status === 0 && fs.readFileSync(kp, 'utf8') === afterFlip,
    `the fit after the flip equals invanim fit --init with the flipped pose: ${r3.stderr.trim().slice(0, 120)}`);
  await shot('3b-flipped.png');
  ok(live.length > 0, `drag moves re-fitted and timed: ${live.length}`);
  timed(live[Math.floor(live.length / 2)] < 16, `a drag move re-fits and redraws the figure within an animation frame (16 ms), median: ${live[Math.floor(live.length / 2)]} ms`);
  await shot('3-dragged.png');
  // the orbit: the camera string follows the slider, the frame still renders
  const moved = await evaluate(`(() => { const o = document.getElementById('orbit'); o.value = 40;
    o.dispatchEvent(new Event('input')); return [document.getElementById('camera').value, document.getElementById('msg').textContent]; })()`);
  const cp = moved[0].split(':').map((g) => g.split(','));
  ok(moved[0] !== cam && cp.length === 3 && cp[0].length === 5 && cp[1].length === 3 && cp[2].length === 3 && moved[1] === '',
    `the orbit slider turns the camera: '${moved[0]}' ${moved[1]}`);
  const tr = spawnSync(INV, ['project', BVH, '--camera', moved[0], '--frame', String(N)], { encoding: 'utf8' });
  ok(tr.status === 0, `the orbited camera string is one invanim takes and sees the body: ${tr.stderr.trim()}`);
  await shot('4-orbited.png');
  // the orbit by dragging: shift held, 40 px across and 20 up turn the eye
  // 20 degrees about the target and tilt it 10 up, its distance kept
  {
    const before = await evaluate("document.getElementById('camera').value");
    const cx = rect[0] + 60, cy = rect[1] + 120;
    await mouse('mousePressed', cx, cy, 8);
    for (let k = 1; k <= 4; k++) await mouse('mouseMoved', cx + 10 * k, cy - 5 * k, 8);
    await mouse('mouseReleased', cx + 40, cy - 20, 8);
    const after = await evaluate("document.getElementById('camera').value");
    const P = (c) => c.split(':').map((g) => g.split(',').map(Number));
    const [a, b] = [P(before), P(after)];
    const da = a[1].map((v, i) => v - a[2][i]), db = b[1].map((v, i) => v - b[2][i]);
    const yaw = (d) => Math.atan2(d[0], d[2]) * 180 / Math.PI, pitch = (d) => Math.atan2(d[1], Math.hypot(d[0], d[2])) * 180 / Math.PI;
    let turn = yaw(db) - yaw(da);
    turn = ((turn + 540) % 360) - 180;
    const tilt = pitch(db) - pitch(da);
    ok(Math.abs(Math.abs(turn) - 20) < 0.05 && Math.abs(tilt + 10) < 0.05 && Math.abs(Math.hypot(...da) - Math.hypot(...db)) < 0.01 &&
      b[2].every((v, i) => Math.abs(v - a[2][i]) < 1e-9),
      `shift-drag orbits the camera: turned ${turn.toFixed(3)} degrees, tilted ${tilt.toFixed(3)}, distance ${Math.hypot(...da).toFixed(3)} -> ${Math.hypot(...db).toFixed(3)}: '${after}'`);
    const tp = spawnSync(INV, ['project', BVH, '--camera', after, '--frame', String(N)], { encoding: 'utf8' });
    ok(tp.status === 0 && await evaluate("document.getElementById('msg').textContent") === '', `the dragged camera string is one invanim takes: ${tp.stderr.trim()}`);
    await shot('4b-orbit-dragged.png');
  }
  // a Y4M video opened by its file picker: the frame shown is the video's luma
  const vp = path.join(TMP, 'clip.y4m');
  execFileSync(INV, ['render', BVH, '--camera', cam, '--frames', `${N - 2}:${N + 1}`, '--textured', '-o', vp], { stdio: 'ignore' });
  const vin = await send('DOM.querySelector', { nodeId: doc.root.nodeId, selector: '#y4mFile' });
  await send('DOM.setFileInputFiles', { nodeId: vin.nodeId, files: [path.resolve(vp)] });
  await waitFor('window.studio.S.video && window.studio.S.video.frames.length === 3', 'the video');
  // (no overlay: the points and the fit cleared first)
  await evaluate(`(() => { window.studio.S.points.clear(); window.studio.S.fitted = null;
    const f = document.getElementById('frame'); f.value = 1; f.dispatchEvent(new Event('change')); return 1; })()`);
  const shown = await evaluate(`(() => { const c = document.getElementById('view'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const out = []; for (let i = 0; i < d.length; i += 4) out.push(d[i]); return [c.width, c.height, out.join(',')]; })()`);
  const vbuf = fs.readFileSync(vp), [vw, vh] = [Number(/ W(\d+)/.exec(vbuf.subarray(0, 100))[1]), Number(/ H(\d+)/.exec(vbuf.subarray(0, 100))[1])];
  let at = vbuf.indexOf(10) + 1;
  at = vbuf.indexOf(10, at) + 1 + vw * vh; // past frame 0 (mono)
  at = vbuf.indexOf(10, at) + 1;
  const luma1 = Array.from(vbuf.subarray(at, at + vw * vh)).join(',');
  ok(shown[0] === vw && shown[1] === vh && shown[2] === luma1, `the page shows the video's frame 1 (${vw}x${vh}) pixel for pixel`);
  await shot('5-video.png');
  // a video the browser decodes itself (WebM, VP8, made by ffmpeg from a
  // rendered Y4M): the frame shown is the source's, up to the codec's loss,
  // and nearer to its own source frame than to one 30 frames away
  if (spawnSync('ffmpeg', ['-version']).status === 0) {
    const src = path.join(TMP, 'clip60.y4m'), webm = path.join(TMP, 'clip60.webm');
    execFileSync(INV, ['render', BVH, '--camera', cam, '--frames', '0:60', '--textured', '-o', src], { stdio: 'ignore' });
    const enc = spawnSync('ffmpeg', ['-y', '-loglevel', 'error', '-i', src, '-c:v', 'libvpx', '-crf', '4', '-b:v', '4M', '-pix_fmt', 'yuv420p', webm], { encoding: 'utf8' });
    if (enc.status !== 0) console.log(`studio browser: the browser-decoded video skipped: ffmpeg could not write WebM: ${enc.stderr.trim().slice(0, 200)}`);
    else {
      await evaluate("(() => { window.studio.videoDecoded = 0; return 1; })()");
      await send('DOM.setFileInputFiles', { nodeId: vin.nodeId, files: [path.resolve(webm)] });
      await waitFor('window.studio.S.video && window.studio.S.video.el && window.studio.videoDecoded > 0', 'the WebM video');
      const sb = fs.readFileSync(src), hw = sb.indexOf(10) + 1;
      const srcFrame = (k) => sb.subarray(hw + k * (6 + vw * vh) + 6, hw + k * (6 + vw * vh) + 6 + vw * vh);
      const res = [];
      for (const k of [10, 40]) {
        const n0 = await evaluate('window.studio.videoDecoded');
        await evaluate(`(() => { const f = document.getElementById('frame'); f.value = ${k}; f.dispatchEvent(new Event('change')); return 1; })()`);
        await waitFor(`window.studio.videoDecoded > ${n0}`, `the WebM's frame ${k}`);
        const px = await evaluate(`(() => { const c = document.getElementById('view'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
          const out = []; for (let i = 0; i < d.length; i += 4) out.push(d[i]); return [c.width, c.height, out.join(',')]; })()`);
        const got = px[2].split(',').map(Number);
        const mad = (ref) => got.reduce((acc, v, i) => acc + Math.abs(v - ref[i]), 0) / got.length;
        res.push([k, px[0], px[1], mad(srcFrame(k)), mad(srcFrame(k === 10 ? 40 : 10))]);
      }
      ok(res.every((r) => r[1] === vw && r[2] === vh && r[3] < 3 && r[3] < r[4] / 2),
        `a WebM decoded by the browser shows the source's frames (mean abs luma error, own frame vs one 30 away): ${res.map((r) => `frame ${r[0]} ${r[3].toFixed(2)} vs ${r[4].toFixed(2)}`).join(', ')}`);
      ok(/^ffmpeg -i '.*clip60\.webm' -r 120(\.\d+)? -pix_fmt gray '.*clip60\.y4m' && invanim track '.*clip60\.y4m' /.test(await evaluate("document.getElementById('trackCmd').textContent")),
        `the track command converts the WebM first: ${await evaluate("document.getElementById('trackCmd').textContent")}`);
      videoSummary = `a WebM decoded by the browser: mean abs luma error ${res.map((r) => `${r[3].toFixed(2)} (frame ${r[0]}; ${r[4].toFixed(2)} against the frame 30 away)`).join(", ")} against its source frames`;
      await shot('5b-webm.png');
    }
  } else console.log('studio browser: the browser-decoded video skipped: no ffmpeg to make one');
  // keyframes loaded back by their picker: frame N shows the saved keyframe
  const kfp = path.join(TMP, 'saved_keyframes.txt');
  fs.writeFileSync(kfp, `# saved\n${kfs}`);
  const kin = await send('DOM.querySelector', { nodeId: doc.root.nodeId, selector: '#kfFile' });
  await send('DOM.setFileInputFiles', { nodeId: kin.nodeId, files: [path.resolve(kfp)] });
  await waitFor(`document.getElementById('kfs').value === ${JSON.stringify(kfs)}`, 'the keyframes loaded back');
  await evaluate(`(() => { const f = document.getElementById('frame'); f.value = ${N}; f.dispatchEvent(new Event('change')); return 1; })()`);
  ok(await evaluate("document.getElementById('kf').value") === kfs, 'keyframes loaded back: their frame shows the saved keyframe');

  // ---- the shot assessment page: a tests/previs script by its picker, its
  // motions by theirs; the report, the findings and the monitor against
  // invanim previs; a shot edited in the table; the script saved (a real
  // download) and run by the CLI; the cut played ----
  // track between the keyframes in the page: a 12-frame Y4M, keyframes at
  // its frames 2 and 8; the BVH downloaded and the overlay shown equal
  // invanim track's; the overlay played
  let trackSummary = '';
  {
    const tv = path.join(TMP, 'track12.y4m'), tk = path.join(TMP, 'track_kf.txt'), to = path.join(TMP, 'track_cli.bvh'), tov = path.join(TMP, 'track_ov.y4m');
    execFileSync(INV, ['render', BVH, '--camera', cam, '--frames', '20:32', '--textured', '-o', tv], { stdio: 'ignore' });
    const bt = fs.readFileSync(BVH, 'latin1').split(/\r?\n/), ft = bt.findIndex((l) => /^\s*frame time/i.test(l));
    const kfText = `2 ${bt[ft + 1 + 22].trim()}\n8 ${bt[ft + 1 + 28].trim()}\n`;
    fs.writeFileSync(tk, kfText);
    execFileSync(INV, ['track', tv, '--skeleton', BVH, '--camera', cam, '--keyframes', tk, '-o', to, '--overlay', tov, '--quiet']);
    await evaluate(`(() => { window.studio.tracked = 0; return 1; })()`);
    await send('DOM.setFileInputFiles', { nodeId: vin.nodeId, files: [path.resolve(tv)] });
    await waitFor('window.studio.S.video && !window.studio.S.video.el && window.studio.S.video.frames.length === 12', 'the 12-frame video');
    await evaluate(`(() => { document.getElementById('camera').value = ${JSON.stringify(cam)}; document.getElementById('camera').dispatchEvent(new Event('change'));
      document.getElementById('kfs').value = ${JSON.stringify(kfText)}; window.studio.S.points.clear(); window.studio.S.fitted = null;
      document.getElementById('track').click(); return 1; })()`);
    await waitFor('window.studio.tracked > 0', 'the track', 60000);
    const trackMs = await evaluate('window.studio.S.track.ms');
    const dlt = path.join(TMP, 'dl_track');
    fs.mkdirSync(dlt, { recursive: true });
    await send('Page.setDownloadBehavior', { behavior: 'allow', downloadPath: dlt });
    await evaluate("(() => { document.getElementById('dlTrack').click(); return 1; })()");
    const got = path.join(dlt, 'tracked.bvh');
    for (let t = 0; t < 100 && !fs.existsSync(got); t++) await sleep(50);
    await sleep(100);
    ok(fs.existsSync(got) && fs.readFileSync(got, 'latin1') === fs.readFileSync(to, 'latin1'), 'the page\'s track (downloaded tracked.bvh) equals invanim track\'s byte for byte');
    await evaluate(`(() => { window.studio.S.fitted = null; const f = document.getElementById('frame'); f.value = 5; f.dispatchEvent(new Event('change')); window.studio.S.fitted = null; return 1; })()`);
    await evaluate(`(() => { window.studio.S.fitted = null; return 1; })()`);
    await evaluate(`(() => { const f = document.getElementById('frame'); f.dispatchEvent(new Event('change')); return 1; })()`);
    const shownT = await evaluate(`(() => { const c = document.getElementById('view'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const out = []; for (let i = 0; i < d.length; i += 4) out.push(d[i]); return out.join(','); })()`);
    const ob = fs.readFileSync(tov);
    let q = ob.indexOf(10) + 1;
    for (let i = 0; i < 5; i++) q = ob.indexOf(10, q) + 1 + vw * vh;
    q = ob.indexOf(10, q) + 1;
    ok(shownT === Array.from(ob.subarray(q, q + vw * vh)).join(','), 'the page shows frame 5 of invanim track\'s overlay pixel for pixel');
    await shot('5c-tracked.png');
    await evaluate(`(() => { window.studio.played = 0; const f = document.getElementById('frame'); f.value = 0; f.dispatchEvent(new Event('change'));
      document.getElementById('playTrack').click(); return 1; })()`);
    await waitFor('window.studio.played === 11', 'the overlay played to its last frame', 5000).catch(() => {});
    ok(await evaluate('window.studio.played') === 11, `the overlay plays to its last frame: ${await evaluate('window.studio.played')}`);
    trackSummary = `; tracked 12 frames in the page in ${(trackMs / 1000).toFixed(2)} s`;
    // the same clip as a WebM the browser decodes: every frame decoded, then
    // tracked; equal to invanim track on a Y4M of the page's own decoded
    // frames (at the rate the page used)
    if (spawnSync('ffmpeg', ['-version']).status === 0) {
      const wv = path.join(TMP, 'track12.webm');
      const enc = spawnSync('ffmpeg', ['-y', '-loglevel', 'error', '-i', tv, '-c:v', 'libvpx', '-crf', '4', '-b:v', '4M', '-pix_fmt', 'yuv420p', wv], { encoding: 'utf8' });
      if (enc.status === 0) {
        await evaluate(`(() => { window.studio.tracked = 0; window.studio.videoDecoded = 0; return 1; })()`);
        await send('DOM.setFileInputFiles', { nodeId: vin.nodeId, files: [path.resolve(wv)] });
        await waitFor('window.studio.S.video && window.studio.S.video.el && window.studio.videoDecoded > 0', 'the WebM clip');
        await evaluate(`(() => { document.getElementById('kfs').value = ${JSON.stringify(kfText)}; document.getElementById('track').click(); return 1; })()`);
        await waitFor('window.studio.tracked > 0', 'the track of the WebM', 60000);
        const dec = await evaluate(`(() => { const V = window.studio.S.video; let s = '';
          for (let f = 0; f < V.n; f++) { const l = V.cache.get(f); for (let i = 0; i < l.length; i += 8192) s += String.fromCharCode.apply(null, l.subarray(i, i + 8192)); }
          return [V.n, V.fps, btoa(s), window.studio.S.track.bvh]; })()`);
        const yv = path.join(TMP, 'track12_decoded.y4m'), yo = path.join(TMP, 'track12_decoded.bvh');
        const planes = Buffer.from(dec[2], 'base64'), np = vw * vh, num = Math.round(dec[1] * 1000);
        const parts = [Buffer.from(`YUV4MPEG2 W${vw} H${vh} F${num}:1000 Ip A1:1 Cmono\n`)];
        for (let f = 0; f < dec[0]; f++) parts.push(Buffer.from('FRAME\n'), planes.subarray(f * np, (f + 1) * np));
        fs.writeFileSync(yv, Buffer.concat(parts));
        const rt = spawnSync(INV, ['track', yv, '--skeleton', BVH, '--camera', cam, '--keyframes', tk, '-o', yo, '--quiet'], { encoding: 'utf8' });
        ok(dec[0] === 12 && rt.status === 0 && fs.readFileSync(yo, 'latin1') === dec[3],
          `a WebM tracked in the page: its ${dec[0]} decoded frames tracked equal invanim track on them: ${rt.stderr.trim().slice(0, 120)}`);
        trackSummary += '; a WebM of it decoded and tracked in the page, equal to invanim track on its decoded frames';
      }
    }
  }
  console.log(`studio browser: ${videoSummary}${trackSummary}`);
  const SP = 'tests/previs/fault_direction.txt';
  const spText = fs.readFileSync(SP, 'latin1');
  const motions = [...spText.matchAll(/^actor\s+\S+\s+(\S+)/gm)].map((m) => path.resolve(path.dirname(SP), m[1]));
  let pvSummary = 'skipped (the motions of ' + SP + ' are not there)';
  if (motions.every((m) => fs.existsSync(m))) {
    // the CLI's findings from its report, read here on their own
    const cliFindings = (rep) => rep.split('\n').flatMap((l) => {
      const w = l.split(' '), out = [];
      if (w[0] === 'shot') for (const t of w) { const m = /^(out_of_frame|occluded|cut_at_joint)=(.*)$/.exec(t); if (m && m[2] !== 'none') out.push(`shot ${w[1]} ${t}`); }
      if (w[0] === 'cut') for (const t of ['line=crossed', 'jump=yes', 'direction=reversed']) if (w.includes(t)) out.push(`cut ${w[1]} ${t}`);
      return out;
    });
    const frameOfFinding = (rep, f) => { const w = f.split(' '), l = rep.split('\n').find((x) => x.startsWith(`${w[0]} ${w[1]} `));
      return w[0] === 'cut' ? Number(/frame=(\d+)/.exec(l)[1]) : Number(w[2].split('@')[1]); };
    const cliPrevis = (script) => {
      const y = path.join(TMP, 'pv_page.y4m');
      const rep = execFileSync(INV, ['previs', script, '-o', y]).toString('latin1');
      return { rep, y4m: fs.readFileSync(y) };
    };
    const pageFindings = () => evaluate("[...document.querySelectorAll('#pvFindings li[data-finding]')].map((l) => l.dataset.finding)");
    const monitor = () => evaluate(`(() => { const c = document.getElementById('pvMonitor'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const out = new Array(c.width * c.height); for (let i = 0; i < out.length; i++) out[i] = d[4 * i]; return [c.width, c.height, out.join(',')]; })()`);
    const y4mFrame = (buf, f, w, h) => { const at = buf.indexOf(10) + 1 + f * (6 + w * h) + 6; return Array.from(buf.subarray(at, at + w * h)).join(','); };
    await evaluate("(() => { document.getElementById('tabShots').click(); return 1; })()");
    const runs = async () => (await evaluate('window.studio.pvRuns || 0'));
    const sin = await send('DOM.querySelector', { nodeId: doc.root.nodeId, selector: '#pvScript' });
    await send('DOM.setFileInputFiles', { nodeId: sin.nodeId, files: [path.resolve(SP)] });
    await waitFor("document.getElementById('pvShots').rows.length === 3", 'the shot table');
    ok(/give every actor's motion/.test(await evaluate("document.getElementById('pvMsg').textContent")), 'the script alone: the page asks for its motions');
    const min = await send('DOM.querySelector', { nodeId: doc.root.nodeId, selector: '#pvMotions' });
    await send('DOM.setFileInputFiles', { nodeId: min.nodeId, files: motions });
    await waitFor('window.studio.pvRuns >= 1', 'the assessment');
    const c1 = cliPrevis(SP);
    const rep1 = await evaluate("document.getElementById('pvReport').textContent");
    ok(rep1 === c1.rep, `the page's assessment equals invanim previs's: page '${rep1.slice(0, 120)}'`);
    const f1 = await pageFindings(), w1 = cliFindings(c1.rep);
    ok(JSON.stringify(f1) === JSON.stringify(w1) && w1.length > 0, `the findings listed are the CLI's: page ${JSON.stringify(f1)} cli ${JSON.stringify(w1)}`);
    await shot('6-shots.png');
    // a finding's mark on the timeline clicked: the monitor shows that frame, the CLI's frame of the cut
    const fr = frameOfFinding(c1.rep, w1[0]);
    const tl = await evaluate("(() => { const r = document.getElementById('pvTimeline').getBoundingClientRect(); return [r.left, r.top, r.width]; })()");
    const nfr = await evaluate('window.studio.shots.P.info.frames');
    const mx = tl[0] + Math.round((fr + 0.5) * tl[2] / nfr) + 2, my = tl[1] + 20;
    await evaluate("(() => { window.studio.shots.seek(0); return 1; })()");
    await mouse('mousePressed', mx, my);
    await mouse('mouseReleased', mx, my);
    await waitFor(`window.studio.pvShown === ${fr}`, `the monitor at the finding's frame ${fr}`, 5000).catch(() => {});
    ok(await evaluate('window.studio.pvShown') === fr, `clicking the mark of '${w1[0]}' seeks to frame ${fr}: ${await evaluate('window.studio.pvShown')}`);
    const mon = await monitor();
    ok(mon[0] === 640 && mon[1] === 360 && mon[2] === y4mFrame(c1.y4m, fr, 640, 360), `the monitor shows frame ${fr} of invanim previs's cut pixel for pixel`);
    await shot('7-finding.png');
    // a shot edited in the table: shot 2 from the walker's left too
    const before = await runs();
    await evaluate(`(() => { const i = document.querySelector('#pvShots tr[data-k="1"] input[data-k="side"]'); i.value = '70';
      i.dispatchEvent(new Event('change')); return 1; })()`);
    await waitFor(`window.studio.pvRuns > ${before}`, 'the assessment re-run');
    const text2 = await evaluate("document.getElementById('pvText').value");
    const want2 = spText.replace('shot 4.5 6 long walker side -60', 'shot 4.5 6 long walker side 70');
    ok(text2 === want2 && want2 !== spText, `the edit rewrote its shot's line only: ${JSON.stringify(text2.split('\n')[5])}`);
    // saved: a real download, the very text; the CLI's assessment of it is the page's
    const dl = path.join(TMP, 'x', 'y', 'z'); // the script's ../../../shared is then TMP/shared
    fs.mkdirSync(dl, { recursive: true });
    try { fs.symlinkSync(path.resolve(path.dirname(SP), '../../../shared'), path.join(TMP, 'shared')); } catch { /* there */ }
    await send('Page.setDownloadBehavior', { behavior: 'allow', downloadPath: dl });
    await evaluate("(() => { document.getElementById('pvSave').click(); return 1; })()");
    const saved = path.join(dl, path.basename(SP));
    for (let t = 0; t < 100 && !fs.existsSync(saved); t++) await sleep(50);
    const savedText = fs.existsSync(saved) ? fs.readFileSync(saved, 'latin1') : '(no download)';
    ok(savedText === want2, `the saved script is the page's text byte for byte (${savedText.length} bytes)`);
    const c2 = cliPrevis(saved);
    const rep2 = await evaluate("document.getElementById('pvReport').textContent");
    const f2 = await pageFindings(), w2 = cliFindings(c2.rep);
    ok(rep2 === c2.rep, `after the edit the page's assessment equals invanim previs's of the saved script`);
    ok(JSON.stringify(f2) === JSON.stringify(w2) && JSON.stringify(f2) !== JSON.stringify(f1),
      `after the edit the findings are the CLI's for the saved script, and changed: ${JSON.stringify(f1)} -> ${JSON.stringify(f2)}`);
    await shot('8-edited.png');
    // the saved script loaded back: the same text, the same table
    await send('DOM.setFileInputFiles', { nodeId: sin.nodeId, files: [saved] });
    await waitFor(`window.studio.pvRuns > ${await runs()} || document.getElementById('pvText').value === ${JSON.stringify(want2)}`, 'the script loaded back');
    await waitFor(`document.getElementById('pvReport').textContent === ${JSON.stringify(c2.rep)}`, 'its assessment', 5000).catch(() => {});
    ok(await evaluate("document.getElementById('pvText').value") === want2 && await evaluate("document.getElementById('pvShots').rows.length") === 3,
      'the saved script loaded back: the same text and table');
    // the cut played: the monitor moves on at the frame rate
    await evaluate("(() => { window.studio.shots.seek(0); window.studio.shots.P.renderMs.length = 0; document.getElementById('pvPlay').click(); return 1; })()");
    await sleep(1500);
    const played = await evaluate("(() => { document.getElementById('pvPlay').click(); return window.studio.pvShown; })()");
    ok(played > 5, `playing the cut: frame ${played} after 1.5 s`);
    const rms = (await evaluate('window.studio.shots.P.renderMs.slice()')).sort((a, b) => a - b);
    await shot('9-played.png');
    const runMs = await evaluate('window.studio.shots.P.runMs');
    pvSummary = `the shot page: ${SP}'s assessment and findings equal invanim previs's before and after a table edit (re-assessed in ${runMs.toFixed(0)} ms), the saved script byte for byte; playing the cut reached frame ${played} in 1.5 s, a frame rendered in median ${rms[rms.length >> 1]?.toFixed(1)} ms (640x360, ${rms.length} frames)`;
  }
  console.log(`studio browser: ${pvSummary}`);
  console.log(`studio browser: page load to first frame ${loadMs} ms from navigation start, no cache (${wallMs} ms wall through the protocol; the first load, the renderer starting, ${coldMs} ms); ${chosen.length} joints clicked; per drag move the figure re-fitted and redrawn in median ${sorted[Math.floor(sorted.length / 2)]?.toFixed(1)} ms, max ${sorted.at(-1)?.toFixed(1)} ms (the preview fit ${liveFit[Math.floor(liveFit.length / 2)]?.toFixed(1)} ms), the CLI's fit on release ${full[0]?.toFixed(1)} ms (31-joint body); screenshots in ${SHOTS}`);
  ws.close();
  finish(failed ? 1 : 0);
} catch (e) {
  console.log(`FAIL browser test: ${e.message}`);
  failed++;
  finish(1);
}
