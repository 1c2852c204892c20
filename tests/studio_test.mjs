// tests/studio_test.mjs BUILD TMP MOCAP - the studio's JS API (studio.js over
// invanim.wasm) against the CLI (BUILD/invanim), byte for byte:
//   fk      every CMU and Bandai BVH under MOCAP: the whole text of invanim fk
//   render  frames of a few files, plain and textured: the luma plane of
//           invanim render --frames F:F+1 (camera from invanim camera)
//   fit     keyframe lines of invanim fit: --init from the pose 6 frames
//           earlier, the BVH's first frame, the rest pose (no MOTION), the
//           depth search
//   pose2d  the page's overlay: the joints invanim project prints
//   errors  bad input: the same messages as the CLI's (its file names
//           replaced by the studio's BVH/points/init labels)
//   track   invanim track's BVH and overlay (before, between and after the
//           keyframes; --no-correction, --no-key-check, a keyframe on the last
//           frame)
//   previs  the scripts of tests/previs and examples/previs/scene.txt: the
//           assessment invanim previs prints, every output frame's camera
//           (--cameras) and frames of the cut (-o OUT.y4m); bad scripts'
//           messages
// Last line: N passed, N failed.
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [B, TMP, MOCAP] = process.argv.slice(2);
const INV = path.join(B, 'invanim');
const { loadInvanim } = await import(pathToFileURL(path.resolve(B, 'studio/studio.js')).href);
const ia = await loadInvanim(fs.readFileSync(path.join(B, 'studio/invanim.wasm')));

let passed = 0, failed = 0;
const ok = (cond, what) => {
  if (cond) passed++;
  else { failed++; console.log(`FAIL ${what}`); }
};
const cli = (args) => execFileSync(INV, args, { maxBuffer: 1 << 30, stdio: ['ignore', 'pipe', 'pipe'] });
const cliErr = (args) => {
  const r = spawnSync(INV, args, { encoding: 'utf8' });
  return { status: r.status, err: r.stderr.trim().split('\n').pop() };
};
const jsErr = (f) => {
  try { f(); return null; } catch (e) { return e.message; }
};
// The first differing line of two texts, for a failure message.
const firstDiff = (a, b) => {
  const la = a.split('\n'), lb = b.split('\n');
  for (let i = 0; i < Math.max(la.length, lb.length); i++)
    if (la[i] !== lb[i]) return `line ${i + 1}: cli '${la[i]}' studio '${lb[i]}'`;
  return 'same lines';
};
// The luma plane of frame 0 of a mono Y4M.
const y4mLuma = (buf, w, h) => {
  const hdr = buf.indexOf(10);
  const fr = buf.indexOf(10, hdr + 1);
  return buf.subarray(fr + 1, fr + 1 + w * h);
};
// MOTION row k of a BVH text.
const bvhRow = (text, k) => {
  const lines = text.split(/\r?\n/);
  const ft = lines.findIndex((l) => /^\s*frame time/i.test(l));
  return lines[ft + 1 + k].trim();
};

const files = [];
const walk = (d) => {
  for (const e of fs.readdirSync(d, { withFileTypes: true })) {
    const p = path.join(d, e.name);
    if (e.isDirectory()) walk(p);
    else if (/\.bvh$/i.test(e.name)) files.push(p);
  }
};
if (MOCAP && fs.existsSync(MOCAP)) walk(MOCAP);
files.sort();

// ---- the number printer on every tie and its neighbours (no data needed) ----
{
  // A one-joint BVH whose root position channels carry chosen Q16.16 values:
  // fk prints them back (the root's origin is its position).
  const vals = [];
  for (let k = 0; k < 64; k++) vals.push((k * 1024 + 512) / 65536, (k * 1024 + 511) / 65536, -(k * 1024 + 513) / 65536);
  vals.push(0.5 / 65536 * 2, -1 / 65536, 32767.9999847412109375, -32767.9999847412109375, 0.9999923706054688);
  const rows = [];
  for (let i = 0; i + 2 < vals.length; i += 3) rows.push(`${vals[i].toFixed(12)} ${vals[i + 1].toFixed(12)} ${vals[i + 2].toFixed(12)}`);
  const bvh = `HIERARCHY\nROOT r\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: ${rows.length}\nFrame Time: 0.04\n${rows.join('\n')}\n`;
  const p = path.join(TMP, 'ties.bvh');
  fs.writeFileSync(p, bvh);
  const want = cli(['fk', p]).toString();
  const got = ia.fk(bvh);
  ok(got === want, `fk of exact ties: ${firstDiff(want, got)}`);
}

// ---- the decimal reader: keyframe values of up to 9 decimals, exponents,
// signs, against the CLI's strtod (invanim keyframes --only writes them back) ----
{
  const nch = 60, lines = [];
  let seed = 12345;
  const rnd = () => { seed = (seed * 1103515245 + 12345) % 2147483648; return seed / 2147483648; };
  const bvh = `HIERARCHY\nROOT r\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n` +
    Array.from({ length: nch / 3 - 1 }, (_, i) => `\tJOINT j${i}\n\t{\n\t\tOFFSET 0 1 0\n\t\tCHANNELS 3 Xposition Yposition Zposition\n`).join('') +
    '\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n' + '\t}\n'.repeat(nch / 3 - 1) + '}\nMOTION\nFrames: 1\nFrame Time: 0.04\n' +
    Array(nch).fill('0').join(' ') + '\n';
  for (let l = 0; l < 40; l++) {
    const v = [];
    for (let k = 0; k < nch; k++) {
      const mag = Math.pow(10, Math.floor(rnd() * 5)) * rnd(), nd = Math.floor(rnd() * 10), sgn = rnd() < 0.5 ? '-' : rnd() < 0.1 ? '+' : '';
      let t = sgn + mag.toFixed(nd);
      const r = rnd();
      if (r < 0.05) t = `${sgn}${Math.floor(mag * 1000)}e-3`;
      else if (r < 0.08) t = `${sgn}0.${Math.floor(rnd() * 1e6)}E+1`;
      else if (r < 0.1) t = `${sgn}.5`;
      else if (r < 0.12) t = `${sgn}${((2 * k * 512 + 1) / 131072).toFixed(17)}`; // exactly half-way between two Q16.16 values
      v.push(t);
    }
    lines.push(`${l} ${v.join(' ')}`);
  }
  const sp = path.join(TMP, 'dec.bvh'), kp = path.join(TMP, 'dec.txt'), op = path.join(TMP, 'dec_out.bvh');
  fs.writeFileSync(sp, bvh);
  fs.writeFileSync(kp, lines.join('\n') + '\n');
  execFileSync(INV, ['keyframes', kp, '--skeleton', sp, '-o', op, '--only']);
  const rows = fs.readFileSync(op, 'utf8').split('\n');
  const at = rows.findIndex((r) => /^Frame Time/.test(r)) + 1;
  let same = 0;
  for (let l = 0; l < lines.length; l++) {
    const got = ia.keyframe(bvh, lines[l] + '\n');
    if (got === `${l} ${rows[at + l]}\n`) same++;
    else console.log(`FAIL decimal line ${l}: ${firstDiff(`${l} ${rows[at + l]}`, got.trimEnd()).slice(0, 200)}`);
  }
  ok(same === lines.length, `the decimal reader equals strtod + ia_fix_from_double on ${lines.length * nch} values`);
  console.log(`studio decimals: ${same} of ${lines.length} keyframe lines (${nch} values each) read as the CLI reads them`);
}

// ---- fk: every file ----
let fkSame = 0, fkLines = 0;
for (const f of files) {
  const text = fs.readFileSync(f, 'latin1');
  const want = cli(['fk', f]).toString('latin1');
  let got;
  try { got = ia.fk(text); } catch (e) { got = `threw ${e.message}`; }
  if (got === want) fkSame++;
  fkLines += want.length ? want.split('\n').length - 1 : 0;
  ok(got === want, `fk ${f}: ${firstDiff(want, got)}`);
}
if (files.length) console.log(`studio fk: ${fkSame} of ${files.length} BVH files byte for byte equal to invanim fk (${fkLines} lines)`);
else console.log(`studio fk: skipped the data files (no ${MOCAP})`);

// ---- render and fit on a few files ----
const pick = files.filter((f) => /cmu.*(01_01|02_01|131_03)|bandai.*(kick|walk|dance)/i.test(f)).slice(0, 3);
if (files.length && pick.length < 3) pick.push(...files.slice(0, 3 - pick.length));
let renderSame = 0, renderN = 0, fitSame = 0, fitN = 0;
for (const f of pick) {
  const text = fs.readFileSync(f, 'latin1');
  const cam = cli(['camera', f]).toString().trim();
  const nframes = Number(/Frames:\s*(\d+)/i.exec(text)[1]);
  for (const fr of [0, Math.floor(nframes / 2), nframes - 1]) {
    for (const textured of [false, true]) {
      const out = path.join(TMP, 'r.y4m');
      cli(['render', f, '--camera', cam, '--frames', `${fr}:${fr + 1}`, '-o', out, ...(textured ? ['--textured'] : [])]);
      const r = ia.render(text, cam, fr, { textured });
      const want = y4mLuma(fs.readFileSync(out), r.width, r.height);
      const same = Buffer.compare(Buffer.from(r.luma), Buffer.from(want)) === 0 && r.luma.length === want.length;
      renderN++;
      if (same) renderSame++;
      ok(same, `render ${f} frame ${fr}${textured ? ' textured' : ''}`);
      // the same pose given as a keyframe line (the page's views of a fit)
      const kr = ia.render(text, cam, 0, { textured, pose: `7 ${bvhRow(text, fr)}\n` });
      ok(Buffer.compare(Buffer.from(kr.luma), Buffer.from(want)) === 0, `render ${f} frame ${fr} as a keyframe pose`);
    }
  }
  // fit: the clicks of frame N (invanim project), from the pose 6 frames earlier
  const n = Math.min(nframes - 1, 30);
  const pts = path.join(TMP, 'p.txt'), init = path.join(TMP, 'i.txt'), kf = path.join(TMP, 'k.txt');
  cli(['project', f, '--camera', cam, '--frame', String(n), '-o', pts]);
  const ptsText = fs.readFileSync(pts, 'latin1');
  // the page's overlay (pose2d) at the same frame: the joints project prints
  const [W, H] = cam.split(':')[0].split(',').slice(3).map(Number);
  const mine = ia.pose2d(text, cam, n).filter((j) => j.u !== null && j.u >= 0 && j.v >= 0 && j.u <= W && j.v <= H)
    .map((j) => `${j.name} ${j.u.toFixed(6)} ${j.v.toFixed(6)}\n`).join('');
  ok(mine === ptsText, `pose2d ${f} frame ${n} = invanim project: ${firstDiff(ptsText, mine)}`);
  const initText = `${n - 6} ${bvhRow(text, n - 6)}\n`;
  fs.writeFileSync(init, initText);
  const hier = text.slice(0, text.search(/^\s*MOTION/im)); // the rest pose: no MOTION rows
  const hp = path.join(TMP, 'h.bvh');
  fs.writeFileSync(hp, hier);
  const few = ptsText.split('\n').filter((l, i) => l && i % 3 === 0).join('\n') + '\n'; // every third joint
  const fp = path.join(TMP, 'few.txt');
  fs.writeFileSync(fp, few);
  const cases = [
    [f, pts, ['--init', init, '--frame', String(n)], () => ia.fit(text, cam, ptsText, initText, { frame: n })],
    [f, pts, ['--init', init], () => ia.fit(text, cam, ptsText, initText)],
    [f, pts, [], () => ia.fit(text, cam, ptsText)],
    [f, pts, ['--init', init, '--depth-search'], () => ia.fit(text, cam, ptsText, initText, { depthSearch: true })],
    [hp, pts, [], () => ia.fit(hier, cam, ptsText)],
    [f, fp, ['--init', init], () => ia.fit(text, cam, few, initText)],
  ];
  // a limb's depth flipped: the forearm's bone mirrored, the fit from there
  {
    const base = ia.fit(text, cam, ptsText, initText, { frame: n });
    const names = ia.pose2d(text, cam, 0, base).map((j) => j.name);
    const joint = names.find((nm) => /^(LeftForeArm|LowerArm_L|LeftLowArm)$/i.test(nm)) || names[Math.min(8, names.length - 1)];
    const flipped = ia.flip(text, cam, base, joint);
    ok(flipped.startsWith(`${n} `) && flipped !== base, `flip ${f} ${joint}: a different keyframe of the same frame`);
    const a = ia.pose2d(text, cam, 0, base).find((j) => j.name === joint), b = ia.pose2d(text, cam, 0, flipped).find((j) => j.name === joint);
    ok(Math.hypot(a.u - b.u, a.v - b.v) < 0.1 * Math.hypot(W, H),
      `flip ${f} ${joint}: the joint stays near its image position (${a.u.toFixed(1)},${a.v.toFixed(1)} -> ${b.u.toFixed(1)},${b.v.toFixed(1)})`);
    const fl = path.join(TMP, 'flip.txt');
    fs.writeFileSync(fl, flipped);
    cases.push([f, pts, ['--init', fl], () => ia.fit(text, cam, ptsText, flipped)]);
  }
  for (const [skel, points, extra, run] of cases) {
    const args = ['fit', '--skeleton', skel, '--camera', cam, '--points', points, '-o', kf, ...extra];
    const r = spawnSync(INV, args, { encoding: 'latin1' });
    const want = r.status === 0 ? fs.readFileSync(kf, 'latin1') : `exit ${r.status}: ${r.stderr}`;
    let got;
    try { got = run(); } catch (e) { got = `threw ${e.message}`; }
    const wantInfo = (r.stderr || '').split('\n')[0].replace(/^invanim fit: /, '');
    fitN++;
    if (got === want) fitSame++;
    ok(got === want, `fit ${f} ${extra.join(' ')}: cli '${want.slice(0, 80)}' studio '${got.slice(0, 80)}'`);
    ok(ia.lastInfo === wantInfo, `fit summary ${f} ${extra.join(' ')}: cli '${wantInfo}' studio '${ia.lastInfo}'`);
  }
}
if (pick.length)
  console.log(`studio render: ${renderSame} of ${renderN} frames equal; fit: ${fitSame} of ${fitN} keyframe lines equal`);

// ---- errors: the CLI's messages ----
{
  const bvh = files.length ? fs.readFileSync(files[0], 'latin1')
    : 'HIERARCHY\nROOT r\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tEnd Site\n\t{\n\t\tOFFSET 0 10 0\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0 0 0 0\n';
  const bp = path.join(TMP, 'e.bvh');
  fs.writeFileSync(bp, bvh);
  for (const cam of ['', '500,160,120,320', '500,160,120,320,240:0,0,0', '500,160,120,320,240:0,0,0:1,2', 'x,160,120,320,240:0,90,400:0,90,0',
    '4,160,120,320,240:0,90,400:0,90,0', '500,160,120,320.5,240:0,90,400:0,90,0', '500,160,120,0,240:0,90,400:0,90,0',
    '500,160,120,320,240:0,90,40000:0,90,0', '500,160,120,320,240:0,90,400:0,90,400', '500,160,120,320,240:0,90,0:0,-90,0',
    '500,160,120,320,240:0,90,400:0,90,0:1', '500,,120,320,240:0,90,400:0,90,0']) {
    const c = cliErr(['render', bp, '--camera', cam, '--frames', '0:1', '-o', path.join(TMP, 'x.y4m')]);
    const j = jsErr(() => ia.render(bvh, cam, 0));
    ok(c.status !== 0 && j === c.err, `render --camera '${cam}': cli '${c.err}' studio '${j}'`);
  }
  const broken = bvh.replace(/OFFSET/, 'OFFSTE');
  fs.writeFileSync(bp, broken);
  const c = cliErr(['fk', bp]);
  const j = jsErr(() => ia.fk(broken));
  ok(c.status === 1 && j === c.err.replace(bp, 'BVH'), `fk of a broken BVH: cli '${c.err}' studio '${j}'`);
  const short = bvh.trimEnd().split('\n').slice(0, -1).join('\n') + '\n';
  fs.writeFileSync(bp, short);
  const c2 = cliErr(['fk', bp]);
  const j2 = jsErr(() => ia.fk(short));
  ok(c2.status === 1 && j2 === c2.err.replace(bp, 'BVH'), `fk of a short BVH: cli '${c2.err}' studio '${j2}'`);
  fs.writeFileSync(bp, bvh);
  const cam = files.length ? cli(['camera', bp]).toString().trim() : '500,160,120,320,240:0,5,100:0,5,0';
  const pp = path.join(TMP, 'ep.txt');
  for (const pts of ['nosuchjoint 10 10\n', `${/ROOT\s+(\S+)/.exec(bvh)[1]} 10\n`, `${/ROOT\s+(\S+)/.exec(bvh)[1]} 10 1e9\n`, '# nothing\n',
    `${/ROOT\s+(\S+)/.exec(bvh)[1]} -50 -50\n`]) {
    fs.writeFileSync(pp, pts);
    const ce = cliErr(['fit', '--skeleton', bp, '--camera', cam, '--points', pp, '-o', path.join(TMP, 'x.txt')]);
    const je = jsErr(() => ia.fit(bvh, cam, pts));
    const want = ce.err.replace(pp + ':', 'points:').replace(pp, 'points').replace(/ of the \d+ clicked/, ' of the clicked')
      .replace(/camera's \d+x\d+ image/, "camera's image");
    ok(ce.status === 1 && je === want, `fit points '${pts.trim()}': cli '${ce.err}' studio '${je}'`);
  }
  try { ia.render(bvh, '500,160,120,320,240:0,90,400:0,90,0', 99999); ok(false, 'render past the last frame'); }
  catch (e) { ok(/frame 99999: the motion has frames 0\.\./.test(e.message), `render past the last frame: ${e.message}`); }
}

// ---- track: between the keyframes, the BVH and the overlay ----
if (pick.length) {
  const f = pick[0], text = fs.readFileSync(f, 'latin1');
  const cam = cli(['camera', f]).toString().trim();
  const vp = path.join(TMP, 'tr.y4m'), kp = path.join(TMP, 'tr_kf.txt'), op = path.join(TMP, 'tr.bvh'), ovp = path.join(TMP, 'tr_ov.y4m');
  cli(['render', f, '--camera', cam, '--frames', '20:32', '--textured', '-o', vp]);
  const y = fs.readFileSync(vp), hdr = y.subarray(0, y.indexOf(10)).toString();
  const W = Number(/ W(\d+)/.exec(hdr)[1]), H = Number(/ H(\d+)/.exec(hdr)[1]), F = / F(\d+):(\d+)/.exec(hdr);
  const frames = [];
  for (let p = y.indexOf(10) + 1; p < y.length;) { const e = y.indexOf(10, p); frames.push(y.subarray(e + 1, e + 1 + W * H)); p = e + 1 + W * H; }
  const video = { width: W, height: H, frames, fpsNum: F ? Number(F[1]) : 0, fpsDen: F ? Number(F[2]) : 0 };
  const key = (i) => `${i} ${bvhRow(text, 20 + i)}`;
  let trSame = 0, trN = 0;
  for (const [kf, extra, opts] of [[`${key(2)}\n# a comment\n${key(8)}\n`, [], {}], [`${key(2)}\n${key(8)}\n`, ['--no-correction'], { correct: false }],
    [`${key(0)}\n${key(6)}\n${key(11)}\n`, ['--no-key-check'], { keyCheck: false }], [`${key(5)}\n`, [], {}]]) {
    fs.writeFileSync(kp, kf);
    cli(['track', vp, '--skeleton', f, '--camera', cam, '--keyframes', kp, '-o', op, '--overlay', ovp, '--quiet', ...extra]);
    let got;
    try { got = ia.track(text, cam, video, kf, opts); } catch (e) { got = { bvh: `threw ${e.message}`, overlay: [] }; }
    const want = fs.readFileSync(op, 'latin1'), o = fs.readFileSync(ovp);
    let same = 0;
    for (let i = 0, q = o.indexOf(10) + 1; i < frames.length; i++) {
      const e = o.indexOf(10, q);
      same += got.overlay[i] && Buffer.compare(Buffer.from(got.overlay[i]), o.subarray(e + 1, e + 1 + W * H)) === 0 ? 1 : 0;
      q = e + 1 + W * H;
    }
    trN++;
    if (got.bvh === want && same === frames.length) trSame++;
    ok(got.bvh === want, `track ${f} keyframes ${kf.split('\n').filter((l) => /^\d/.test(l)).map((l) => l.split(' ')[0]).join(',')} ${extra.join(' ')}: ${firstDiff(want, got.bvh).slice(0, 200)}`);
    ok(same === frames.length, `track ${f} ${extra.join(' ')}: ${same} of ${frames.length} overlay frames equal`);
  }
  for (const [kf, re] of [[`${key(8)}\n${key(2)}\n`, /^invanim track: keyframes:2: frame 2 is not after/], [`${key(12)}\n`, /^invanim track: keyframes:1: frame 12 is past the video's last frame 11$/],
    [`3 1 2\n`, /^invanim track: keyframes:1: 2 channel values, the skeleton has \d+$/], ['# none\n', /^invanim track: keyframes: no keyframe line$/]]) {
    const j = jsErr(() => ia.track(text, cam, video, kf));
    ok(j !== null && re.test(j), `track refuses bad keyframes: ${j}`);
  }
  console.log(`studio track: ${trSame} of ${trN} tracks (BVH and overlay, ${frames.length} frames) equal to invanim track's`);
}

// ---- previs: the shot assessment ----
{
  const scripts = fs.readdirSync('tests/previs').filter((f) => f.endsWith('.txt')).sort()
    .map((f) => path.join('tests/previs', f)).concat(['examples/previs/scene.txt']);
  const motionOf = (sp) => (m) => fs.readFileSync(path.resolve(path.dirname(sp), m), 'latin1');
  const have = (sp) => ia.previsScript(fs.readFileSync(sp, 'latin1')).actors.every((a) => fs.existsSync(path.resolve(path.dirname(sp), a.motion)));
  // the short scripts at the CLI's default size, the rest at 320x180 (a
  // quarter of the CLI's rendering time)
  const full = new Set(['tests/previs/passerby.txt', 'tests/previs/occluded.txt', 'tests/previs/fault_direction.txt']);
  let reps = 0, repSame = 0, camN = 0, camSame = 0, frN = 0, frSame = 0, findings = 0;
  for (const sp of scripts) {
    if (!have(sp)) { console.log(`studio previs: skipped ${sp} (its motions are not there)`); continue; }
    const size = full.has(sp) ? [640, 360] : [320, 180];
    const out = path.join(TMP, 'pv.y4m'), cams = path.join(TMP, 'pv_cams.txt');
    const want = cli(['previs', sp, '-o', out, '--cameras', cams, '--size', `${size[0]}x${size[1]}`]).toString('latin1');
    let got;
    try { got = ia.previs(fs.readFileSync(sp, 'latin1'), motionOf(sp), { name: sp, size }); } catch (e) { got = `threw ${e.message}`; }
    reps++;
    if (got === want) repSame++;
    ok(got === want, `previs ${sp}: ${firstDiff(want, got)}`);
    findings += Number(/findings=(\d+)/.exec(want)[1]);
    const info = ia.previsInfo, cl = fs.readFileSync(cams, 'utf8').split('\n');
    ok(info.frames === cl.length - 1, `previs ${sp}: ${info.frames} frames, the CLI ${cl.length - 1}`);
    let cs = 0;
    for (let i = 0; i < info.frames; i++) cs += ia.previsCamera(i) === cl[i];
    camN += info.frames; camSame += cs;
    ok(cs === info.frames, `previs ${sp}: ${cs} of ${info.frames} cameras equal to --cameras's`);
    // every shot's first and last frame, and the frame the cut lands on
    const y = fs.readFileSync(out), hdr = y.indexOf(10), n = size[0] * size[1];
    const at = new Set();
    for (const s of info.shots) { at.add(s.first); at.add(s.first + s.frames - 1); }
    for (const f of at) {
      const r = ia.previsFrame(f), off = hdr + 1 + f * (6 + n) + 6;
      const same = r.width === size[0] && r.height === size[1] && Buffer.compare(Buffer.from(r.luma), y.subarray(off, off + n)) === 0;
      frN++; if (same) frSame++;
      ok(same, `previs ${sp}: frame ${f} of the cut`);
    }
  }
  if (reps) console.log(`studio previs: ${repSame} of ${reps} assessments (${findings} findings), ${camSame} of ${camN} cameras, ${frSame} of ${frN} frames of the cut equal to invanim previs's`);
  // bad scripts: the CLI's messages (the script's path named the same)
  const walkp = path.resolve('../shared/data/mocap/bandai/dataset-2/dataset-2_walk_normal_001.bvh');
  const bad = ['actor a x.bvh at 0\nshot 0 1 long a\n', 'shot 0 1 long nobody\n', `actor w ${walkp}\nshot 0 1 huge w\n`,
    `actor w ${walkp}\nshot 2 3 long w\nshot 1 2 long w\n`, '# nothing\n', `actor w ${walkp}\nshot 0 1 long w lens x\n`,
    `actor w ${walkp}\nactor w ${walkp}\nshot 0 1 long w\n`, `actor w ${walkp}\nshot 0 1 long w:Nose\n`,
    `actor w ${walkp}\nshot 0 1 long w angle sideways\n`, `actor w ${walkp}\nshot 0 1 long w over w2\n`];
  const bp = path.join(TMP, 'bad_script.txt');
  let errSame = 0;
  for (const b of bad) {
    if (b.includes(walkp) && !fs.existsSync(walkp) && b.includes(':Nose')) continue;
    fs.writeFileSync(bp, b);
    const c = cliErr(['previs', bp, '-o', path.join(TMP, 'bad.y4m')]);
    const j = jsErr(() => ia.previs(b, motionOf(bp), { name: bp }));
    if (c.status === 1 && j === c.err) errSame++;
    ok(c.status === 1 && j === c.err, `previs of a bad script: cli '${c.err}' studio '${j}'`);
  }
  console.log(`studio previs: ${errSame} of ${bad.length} bad scripts refused with the CLI's message`);
}

console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
