// studio.js - the invanim core in the browser (and node): an ES module over
// invanim.wasm (invanim.c built for wasm32 by `make studio`, no Emscripten).
//
//   const ia = await loadInvanim(wasmBytes);
//   ia.fk(bvhText)                         -> the text `invanim fk` prints
//   ia.render(bvhText, camera, frame, {textured})
//                                          -> {width, height, luma}: the frame
//                                             `invanim render --frames F:F+1` writes
//                                             ({pose: keyframeLine}: that pose instead)
//   ia.fit(skeletonText, camera, pointsText, initText, {frame, depthSearch})
//                                          -> the keyframe line `invanim fit` writes
//                                             (ia.lastInfo: its stderr summary;
//                                             {live: true}: the page's quick preview
//                                             while dragging, not the CLI's fit)
//   ia.track(skeletonText, camera, video, keyframesText, {correct, keyCheck})
//                                          -> {bvh, overlay}: what `invanim track -o
//                                             OUT.bvh --overlay OV.y4m` writes (the
//                                             overlay's luma planes)
//   ia.previs(scriptText, motions, {name, size: [W, H]})
//                                          -> the assessment `invanim previs` prints
//                                             (motions: {path: bvhText}, the paths as
//                                             the script writes them, or a function
//                                             path -> bvhText; name: the script's in
//                                             messages); ia.previsInfo: {frames, fps,
//                                             shots: [{line, first, frames}], actors,
//                                             width, height}
//   ia.previsFrame(frame, {textured})      -> {width, height, luma}: that frame of
//                                             the cut (invanim previs -o OUT.y4m)
//   ia.previsCamera(frame)                 -> its line of invanim previs --cameras
//   ia.previsScript(scriptText, {name})    -> {actors: [{name, motion, line}],
//                                             shots: [{line}]} (the core's parse)
//
// Errors are thrown as Error with the core's message.

const enc = new TextEncoder();
const dec = new TextDecoder();

export async function loadInvanim(wasmBytes) {
  const { module, instance } = await WebAssembly.instantiate(wasmBytes, {});
  // the shot assessment keeps its actors and cameras in an instance of its
  // own, made when first used (the module is compiled already)
  let pvx = null;
  const pvI = () => pvx || (pvx = new WebAssembly.Instance(module, {}).exports);
  const x = instance.exports;
  const mem = () => new Uint8Array(x.memory.buffer);
  const cstr = (p) => {
    const m = mem();
    let e = p;
    while (m[e]) e++;
    return dec.decode(m.subarray(p, e));
  };
  // Copy a string (or bytes) into the arena: [pointer, length].
  const put = (s) => {
    const b = typeof s === 'string' ? enc.encode(s) : s;
    const p = x.st_alloc(b.length);
    if (!p) throw new Error('invanim: out of memory');
    mem().set(b, p);
    return [p, b.length];
  };
  const check = (rc, what) => {
    if (rc !== 0) throw new Error(`invanim ${what}: ${cstr(x.st_error())}`);
  };
  // The BVH text stays in the wasm memory between calls (the page calls
  // with the same text on every drag move): copied once, kept below the
  // arena's reset point.
  let pinned = { text: null, at: [0, 0] };
  const begin = (bvhText) => {
    if (bvhText !== pinned.text) {
      x.st_unpin();
      pinned = { text: null, at: [0, 0] };
      const at = put(bvhText);
      x.st_pin();
      pinned = { text: bvhText, at };
    }
    x.st_reset();
    return pinned.at;
  };
  const out = () => mem().slice(x.st_out_ptr(), x.st_out_ptr() + x.st_out_len());
  const api = {
    exports: x,
    lastInfo: '',
    fk(bvhText) {
      const [b, bl] = begin(bvhText);
      check(x.st_fk(b, bl), 'fk');
      return dec.decode(out());
    },
    render(bvhText, camera, frame = 0, opts = {}) {
      const [b, bl] = begin(bvhText);
      const [c, cl] = put(String(camera));
      const [k, kl] = opts.pose ? put(opts.pose) : [0, 0];
      check(x.st_render(b, bl, c, cl, frame | 0, opts.textured ? 1 : 0, k, kl), 'render');
      const luma = out();
      return { width: x.st_width(), height: x.st_height(), luma };
    },
    fit(skeletonText, camera, pointsText, initText = null, opts = {}) {
      const [s, sl] = begin(skeletonText);
      const [c, cl] = put(String(camera));
      const [p, pl] = put(pointsText);
      const [i, il] = initText ? put(initText) : [0, 0];
      const frame = opts.frame === undefined || opts.frame === null ? -1 : opts.frame | 0;
      check(x.st_fit(s, sl, c, cl, p, pl, i, il, frame, (opts.depthSearch ? 1 : 0) | (opts.live ? 2 : 0)), 'fit');
      api.lastInfo = cstr(x.st_info());
      return dec.decode(out());
    },
    // A keyframe line as fit --init and track --keyframes read it, written
    // back with 6 decimals (throws the CLI's message on a bad one).
    keyframe(bvhText, kfText) {
      const [b, bl] = begin(bvhText);
      const [k, kl] = put(kfText);
      check(x.st_keyframe(b, bl, k, kl), 'keyframe');
      return dec.decode(out());
    },
    // The keyframe kfText with the bone into joint `joint` (a name) mirrored
    // in depth (the other of the two poses one view cannot tell apart), the
    // limb below turning with it: a keyframe line, an init for fit.
    flip(bvhText, camera, kfText, joint) {
      const names = api.pose2d(bvhText, camera, 0, kfText).map((j) => j.name);
      const j = names.indexOf(joint);
      if (j < 0) throw new Error(`invanim flip: no joint '${joint}'`);
      const [b, bl] = begin(bvhText);
      const [c, cl] = put(String(camera));
      const [k, kl] = put(kfText);
      check(x.st_flip(b, bl, c, cl, k, kl, j), 'flip');
      return dec.decode(out());
    },
    // The page's overlay: every joint of BVH frame `frame` (or of the
    // keyframe line kfText) in the image: [{name, parent, u, v}] (u, v null
    // behind the camera).
    pose2d(bvhText, camera, frame = 0, kfText = null) {
      const [b, bl] = begin(bvhText);
      const [c, cl] = put(String(camera));
      const [k, kl] = kfText ? put(kfText) : [0, 0];
      check(x.st_pose2d(b, bl, c, cl, frame | 0, k, kl), 'pose2d');
      return dec.decode(out()).split('\n').filter((l) => l).map((l) => {
        const f = l.split(' ');
        const v = f.pop(), u = f.pop(), parent = Number(f.pop());
        return { name: f.join(' '), parent, u: u === '-' ? null : Number(u), v: v === '-' ? null : Number(v) };
      });
    },
    // invanim track VIDEO --skeleton S --camera C --keyframes K -o OUT.bvh
    // --overlay OV.y4m: video {width, height, frames: [luma planes], fpsNum,
    // fpsDen} (fpsNum 0: no F tag); opts {correct: false} --no-correction,
    // {keyCheck: false} --no-key-check.  -> {bvh: OUT.bvh's text, overlay:
    // [the overlay's luma planes]}
    track(skeletonText, camera, video, keyframesText, opts = {}) {
      const [s, sl] = begin(skeletonText);
      const [c, cl] = put(String(camera));
      const [k, kl] = put(keyframesText);
      const npix = video.width * video.height, n = video.frames.length;
      const fp = x.st_alloc(Math.max(1, npix * n));
      if (!fp) throw new Error('invanim track: out of memory');
      video.frames.forEach((f, i) => mem().set(f.subarray(0, npix), fp + i * npix));
      check(x.st_track(s, sl, c, cl, k, kl, fp, n, video.fpsNum | 0, video.fpsDen | 0,
        (opts.correct === false ? 1 : 0) | (opts.keyCheck === false ? 2 : 0)), 'track');
      const bvh = dec.decode(out()), ov = x.st_track_overlay(), m = mem();
      const overlay = Array.from({ length: n }, (_, i) => m.slice(ov + i * npix, ov + (i + 1) * npix));
      return { bvh, overlay };
    },
    previsScript(scriptText, opts = {}) {
      return previsParse(scriptText, opts.name || 'script.txt');
    },
    previs(scriptText, motions, opts = {}) {
      const name = opts.name || 'script.txt';
      const [w, h] = opts.size || [640, 360];
      const sc = previsParse(scriptText, name);
      const nm = pvPut(name);
      sc.actors.forEach((a, i) => {
        const text = typeof motions === 'function' ? motions(a.motion) : motions[a.motion];
        if (typeof text !== 'string')
          throw new Error(`invanim previs: ${name}:${a.line}: actor ${a.name}'s motion ${a.motion} was not given`);
        const [b, bl] = pvPut(text), [m, ml] = pvPut(a.motion);
        pvCheck(pvI().st_previs_motion(i, b, bl, m, ml, nm[0], nm[1]));
      });
      pvCheck(pvI().st_previs_run(w | 0, h | 0, nm[0], nm[1]));
      const report = dec.decode(pvOut());
      pvI().st_pin(); // the actors and cameras stay for previsFrame
      const shots = sc.shots.map((s, k) => ({ line: s.line, first: pvI().st_previs_shot_first(k), frames: pvI().st_previs_shot_frames(k) }));
      api.previsInfo = { frames: pvI().st_previs_frames(), fps: pvI().st_previs_fps(), shots, actors: sc.actors, width: w, height: h };
      return report;
    },
    previsFrame(frame, opts = {}) {
      pvI().st_reset();
      pvCheck(pvI().st_previs_frame(frame | 0, opts.textured ? 1 : 0));
      return { width: pvI().st_width(), height: pvI().st_height(), luma: pvOut() };
    },
    previsCamera(frame) {
      pvI().st_reset();
      pvCheck(pvI().st_previs_camera(frame | 0));
      return dec.decode(pvOut());
    },
  };
  // the previs instance: everything from the script's parse on lives in its arena
  const pvMem = () => new Uint8Array(pvI().memory.buffer);
  const pvPut = (str) => {
    const b = enc.encode(str);
    const p = pvI().st_alloc(b.length);
    if (!p) throw new Error('invanim: out of memory');
    pvMem().set(b, p);
    return [p, b.length];
  };
  const pvOut = () => pvMem().slice(pvI().st_out_ptr(), pvI().st_out_ptr() + pvI().st_out_len());
  const pvCheck = (rc) => {
    if (rc !== 0) {
      const m = pvMem(), p = pvI().st_error();
      let e = p;
      while (m[e]) e++;
      throw new Error(`invanim previs: ${dec.decode(m.subarray(p, e))}`);
    }
  };
  function previsParse(scriptText, name) {
    pvI().st_unpin();
    const [t, tl] = pvPut(scriptText), [n, nl] = pvPut(name);
    pvCheck(pvI().st_previs_parse(t, tl, n, nl));
    const actors = [], shots = [];
    for (const l of dec.decode(pvOut()).split('\n')) {
      const f = l.split(' ');
      if (f[0] === 'actor') actors.push({ name: f[1], motion: f.slice(2, -1).join(' '), line: Number(f[f.length - 1]) });
      else if (f[0] === 'shot') shots.push({ line: Number(f[2]) });
    }
    return { actors, shots };
  }
  return api;
}
