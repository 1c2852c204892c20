// shots.js - the studio's shot assessment panel (index.html#shots): the
// script `invanim previs` reads as an editable shot table, its assessment by
// the wasm core (ia.previs: the CLI's report byte for byte), the findings
// listed and marked on the timeline, and a monitor playing the cut (each
// frame rendered by the core from its shot's solved camera, the CLI's
// OUT.y4m frame).  The script text is the document: a table edit rewrites
// its shot's line only, every other line (comments, actors) stays as it
// was, and saving writes that text.

const SIZES = ['extreme-long', 'long', 'medium-long', 'medium', 'medium-close', 'close-up', 'extreme-close-up'];
const ANGLES = ['', 'eye', 'high', 'low', 'overhead'];
const MOVES = ['', 'static', 'pan', 'tilt', 'dolly', 'track'];
const OPTS = ['angle', 'side', 'move', 'lens', 'over'];

const esc = (s) => String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/"/g, '&quot;');

// A shot line's words (before any `#`): shot START END SIZE SUBJECT [KEY VALUE]...
export function shotFields(line) {
  const hash = line.indexOf('#');
  const body = hash < 0 ? line : line.slice(0, hash);
  const w = body.trim().split(/\s+/);
  const f = { start: w[1] || '', end: w[2] || '', size: w[3] || '', subject: w[4] || '', comment: hash < 0 ? '' : line.slice(hash) };
  for (const k of OPTS) f[k] = '';
  for (let i = 5; i + 1 < w.length; i += 2) f[w[i]] = w[i + 1];
  return f;
}
// ... and back: the options in the script's order, empty ones left out.
export function shotLine(f) {
  let s = `shot ${f.start} ${f.end} ${f.size} ${f.subject}`;
  for (const k of OPTS) if (String(f[k] || '').trim()) s += ` ${k} ${String(f[k]).trim()}`;
  return f.comment ? `${s} ${f.comment}` : s;
}

// The findings of a report (the CLI's words): [{what, shot, cut, frame, text}].
export function findingsOf(report) {
  const out = [];
  for (const l of report.split('\n')) {
    const w = l.split(' ');
    const kv = Object.fromEntries(w.slice(2).map((t) => t.split('=')));
    if (w[0] === 'shot') {
      for (const k of ['out_of_frame', 'occluded', 'cut_at_joint']) {
        if (!kv[k] || kv[k] === 'none') continue;
        const [n, at] = kv[k].split('@');
        out.push({ what: `${k}=${kv[k]}`, shot: Number(w[1]), frame: Number(at),
          text: k === 'cut_at_joint' ? `shot ${w[1]}: the frame edge cuts at the ${n}, from frame ${at}`
            : `shot ${w[1]}: ${k === 'occluded' ? 'the subject occluded' : 'out of frame'} ${n} frames, from frame ${at}` });
      }
    } else if (w[0] === 'cut') {
      const at = Number(kv.frame);
      if (kv.line === 'crossed') out.push({ what: 'line=crossed', cut: Number(w[1]), frame: at, text: `cut ${w[1]}: the line of action crossed (frame ${at})` });
      if (kv.jump === 'yes') out.push({ what: 'jump=yes', cut: Number(w[1]), frame: at, text: `cut ${w[1]}: a jump cut (frame ${at})` });
      if (kv.direction === 'reversed') out.push({ what: 'direction=reversed', cut: Number(w[1]), frame: at, text: `cut ${w[1]}: the screen direction reversed (frame ${at})` });
    }
  }
  return out;
}

export function shotsPanel(ia, $) {
  const P = {
    text: '', name: 'script.txt', motions: new Map(), report: '', info: null, findings: [],
    frame: 0, playing: false, cache: new Map(), renderMs: [], runMs: 0, error: '',
  };
  const say = (m) => { P.error = m || ''; $('pvMsg').textContent = P.error; };
  const base = (p) => p.split(/[\\/]/).pop();
  // the motion of a script path: a file given by that path's name
  const motionText = (p) => P.motions.get(base(p));

  function motionStatus(actors) {
    $('pvActors').innerHTML = actors.map((a) => `<li>${esc(a.name)}: ${esc(a.motion)} ${motionText(a.motion) === undefined
      ? '<b class="missing">(not given: open it)</b>' : '(given)'}</li>`).join('');
  }

  // The text re-read (the core's parse), the table rebuilt when asked, the
  // assessment re-run and shown.
  function run(rebuild = true) {
    say('');
    let sc;
    try { sc = ia.previsScript(P.text, { name: P.name }); } catch (e) { say(e.message); return; }
    motionStatus(sc.actors);
    P.lines = sc.shots.map((s) => s.line);
    if (rebuild) table(sc);
    if (sc.actors.some((a) => motionText(a.motion) === undefined)) {
      say('give every actor\'s motion (the BVH files the script names) to assess the shots');
      return;
    }
    const t = performance.now();
    try {
      P.report = ia.previs(P.text, motionText, { name: P.name });
    } catch (e) { say(e.message); return; }
    P.runMs = performance.now() - t;
    P.info = ia.previsInfo;
    P.findings = findingsOf(P.report);
    P.cache.clear();
    $('pvReport').textContent = P.report;
    $('pvFindings').innerHTML = P.findings.length
      ? P.findings.map((f, i) => `<li data-finding="${esc(`${f.shot ? `shot ${f.shot}` : `cut ${f.cut}`} ${f.what}`)}" data-frame="${f.frame}" data-i="${i}">${esc(f.text)}</li>`).join('')
      : '<li class="none">no findings</li>';
    for (const li of $('pvFindings').querySelectorAll('li[data-frame]')) li.onclick = () => seek(Number(li.dataset.frame));
    $('pvRunInfo').textContent = `assessed in ${P.runMs.toFixed(0)} ms: ${P.info.frames} frames`;
    seek(Math.min(P.frame, P.info.frames - 1));
    window.studio.pvRuns = (window.studio.pvRuns || 0) + 1;
  }

  function table(sc) {
    const lines = P.text.split('\n');
    const actors = sc.actors.map((a) => a.name);
    const sel = (opts, v, k) => `<select data-k="${k}">${(opts.includes(v) ? opts : [v, ...opts]).map((o) => `<option${o === v ? ' selected' : ''}>${esc(o)}</option>`).join('')}</select>`;
    const txt = (v, k, w = 4) => `<input type="text" data-k="${k}" value="${esc(v)}" style="width:${w}em">`;
    $('pvShots').innerHTML = '<tr><th>#</th><th>start s</th><th>end s</th><th>size</th><th>subject</th><th>angle</th><th>side °</th><th>move</th><th>lens mm</th><th>over</th><th></th></tr>' +
      sc.shots.map((s, k) => {
        const f = shotFields(lines[s.line - 1].replace(/\r$/, ''));
        return `<tr data-k="${k}"><td>${k + 1}</td><td>${txt(f.start, 'start')}</td><td>${txt(f.end, 'end')}</td><td>${sel(SIZES, f.size, 'size')}</td>` +
          `<td>${txt(f.subject, 'subject', 8)}</td><td>${sel(ANGLES, f.angle, 'angle')}</td><td>${txt(f.side, 'side')}</td>` +
          `<td>${sel(MOVES, f.move, 'move')}</td><td>${txt(f.lens, 'lens')}</td><td>${sel(['', ...actors], f.over, 'over')}</td>` +
          `<td><button data-del="${k}" title="remove this shot">×</button></td></tr>`;
      }).join('');
    for (const el of $('pvShots').querySelectorAll('[data-k] input, [data-k] select')) el.onchange = () => edit(el);
    for (const b of $('pvShots').querySelectorAll('button[data-del]')) b.onclick = () => removeShot(Number(b.dataset.del));
    $('pvText').value = P.text;
  }

  // One cell edited: its shot's line rewritten in the text, the rest kept.
  function edit(el) {
    const k = Number(el.closest('tr').dataset.k), ln = P.lines[k] - 1;
    const lines = P.text.split('\n'), cr = lines[ln].endsWith('\r') ? '\r' : '';
    const f = shotFields(lines[ln].replace(/\r$/, ''));
    f[el.dataset.k] = el.value.trim();
    lines[ln] = shotLine(f) + cr;
    P.text = lines.join('\n');
    $('pvText').value = P.text;
    run(false);
  }
  function removeShot(k) {
    const lines = P.text.split('\n');
    lines.splice(P.lines[k] - 1, 1);
    P.text = lines.join('\n');
    run();
  }
  function addShot() {
    let sc;
    try { sc = ia.previsScript(P.text, { name: P.name }); } catch (e) { say(e.message); return; }
    const lines = P.text.split('\n');
    const last = sc.shots.length ? shotFields(lines[sc.shots.at(-1).line - 1]) : null;
    const t = last ? Number(last.end) : 0, who = last ? last.subject : sc.actors[0]?.name || 'ACTOR';
    const line = `shot ${t} ${t + 2} long ${who}`;
    if (P.text.length && !P.text.endsWith('\n')) P.text += '\n';
    P.text += line + '\n';
    run();
  }

  // ---- the monitor and the timeline ----
  function frameImage(f) {
    let im = P.cache.get(f);
    if (!im) {
      const t = performance.now();
      const r = ia.previsFrame(f, { textured: $('pvTextured').checked });
      im = new ImageData(r.width, r.height);
      for (let i = 0; i < r.width * r.height; i++) { im.data[4 * i] = im.data[4 * i + 1] = im.data[4 * i + 2] = r.luma[i]; im.data[4 * i + 3] = 255; }
      P.renderMs.push(performance.now() - t);
      if (P.cache.size > 600) P.cache.clear();
      P.cache.set(f, im);
    }
    return im;
  }
  function shotOf(f) {
    const s = P.info.shots;
    let k = s.length - 1;
    while (k > 0 && s[k].first > f) k--;
    return k;
  }
  function seek(f) {
    if (!P.info) return;
    P.frame = Math.max(0, Math.min(P.info.frames - 1, f | 0));
    const cv = $('pvMonitor');
    cv.width = P.info.width; cv.height = P.info.height;
    try { cv.getContext('2d').putImageData(frameImage(P.frame), 0, 0); } catch (e) { say(e.message); }
    const k = shotOf(P.frame);
    $('pvFrame').textContent = `frame ${P.frame} of ${P.info.frames}, shot ${k + 1}`;
    $('pvCamera').value = ia.previsCamera(P.frame).replace(/^\d+ /, '');
    timeline();
    window.studio.pvShown = P.frame;
  }
  function timeline() {
    const cv = $('pvTimeline'), g = cv.getContext('2d'), W = cv.width, H = cv.height, n = P.info.frames;
    const x = (f) => (f + 0.5) * W / n;
    g.clearRect(0, 0, W, H);
    P.info.shots.forEach((s, k) => {
      g.fillStyle = k % 2 ? '#8aa' : '#acc';
      g.fillRect(s.first * W / n, 14, s.frames * W / n, H - 14);
      g.fillStyle = '#000'; g.font = '11px sans-serif';
      g.fillText(String(k + 1), s.first * W / n + 3, H - 6);
    });
    g.fillStyle = '#d00';
    for (const f of P.findings) { g.beginPath(); g.moveTo(x(f.frame) - 5, 0); g.lineTo(x(f.frame) + 5, 0); g.lineTo(x(f.frame), 12); g.fill(); g.fillRect(x(f.frame) - 1, 12, 2, H - 12); }
    g.fillStyle = '#00f';
    g.fillRect(x(P.frame) - 1, 0, 2, H);
  }
  // a click on the timeline: a finding's mark within 6 px seeks to it, else that frame
  $('pvTimeline').onclick = (ev) => {
    if (!P.info) return;
    const cv = $('pvTimeline'), r = cv.getBoundingClientRect(), px = (ev.clientX - r.left) * cv.width / r.width;
    const n = P.info.frames, x = (f) => (f + 0.5) * cv.width / n;
    const near = P.findings.map((f) => [Math.abs(x(f.frame) - px), f.frame]).sort((a, b) => a[0] - b[0])[0];
    seek(near && near[0] <= 6 ? near[1] : Math.floor(px * n / cv.width));
  };
  // playing: the cut at its frame rate, frames rendered as they come (a
  // frame late is skipped, so the cut keeps its time)
  function play() {
    if (!P.info) return;
    P.playing = !P.playing;
    $('pvPlay').textContent = P.playing ? 'pause' : 'play';
    if (!P.playing) return;
    const fps = P.info.fps, f0 = P.frame >= P.info.frames - 1 ? 0 : P.frame, t0 = performance.now();
    const tick = () => {
      if (!P.playing) return;
      const f = f0 + Math.floor((performance.now() - t0) * fps / 1000);
      if (f >= P.info.frames) { seek(P.info.frames - 1); P.playing = false; $('pvPlay').textContent = 'play'; return; }
      seek(f);
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }
  $('pvPlay').onclick = play;
  $('pvPrev').onclick = () => seek(P.frame - 1);
  $('pvNext').onclick = () => seek(P.frame + 1);
  $('pvTextured').onchange = () => { P.cache.clear(); seek(P.frame); };
  $('pvAdd').onclick = addShot;
  $('pvText').onchange = () => { P.text = $('pvText').value; run(); };
  $('pvCopyCam').onclick = () => navigator.clipboard?.writeText($('pvCamera').value);

  async function openScript(f) {
    P.text = await f.text();
    P.name = f.name;
    P.frame = 0;
    run();
  }
  async function openMotions(files) {
    for (const f of files) P.motions.set(f.name, await f.text());
    if (P.text) run();
  }
  $('pvScript').onchange = (ev) => ev.target.files[0] && openScript(ev.target.files[0]);
  $('pvMotions').onchange = (ev) => ev.target.files.length && openMotions([...ev.target.files]);
  // saved: exactly the text the table and the box show (invanim previs reads it)
  $('pvSave').onclick = () => {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([P.text], { type: 'text/plain' }));
    a.download = P.name;
    a.click();
  };
  return { P, run, seek, openScript, openMotions };
}
