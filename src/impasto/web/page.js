// impasto's web page: a painting and its relief drawn with WebGL2 by the package's own shaders (composed
// and turned into GLSL ES 3.00 when the page was written), with the uniforms impasto's renderer sets.
// Settings have the keys of impasto's settings files (impasto render --settings / --save-settings).
(() => {
  "use strict";
  const DATA = JSON.parse(document.getElementById("impasto-data").textContent);
  const FACTS = DATA.facts;
  const $ = (id) => document.getElementById(id);

  // ---------------------------------------------------------------- settings (the settings files' keys)
  const clone = (x) => JSON.parse(JSON.stringify(x));
  const PARTS = ["material", "light", "camera"];

  function merged(base, changes) {
    const out = clone(base);
    for (const [k, v] of Object.entries(changes || {})) {
      if (PARTS.includes(k) && v && typeof v === "object") {
        // a light of another kind, or a camera of another preset, replaces the table; else keys merge
        const replace = (k === "light" && v.kind && v.kind !== out.light.kind) || (k === "camera" && v.preset && v.preset !== out.camera.preset);
        out[k] = replace ? clone(v) : Object.assign(out[k] || {}, clone(v));
      } else {
        out[k] = clone(v);
      }
    }
    if (out.light.kind === "point") delete out.light.direction; else delete out.light.position;
    return out;
  }
  const PAGE = merged(DATA.defaults, DATA.settings); // what the page opens on (and reset returns to)

  // ---------------------------------------------------------------- math: row-major 4x4, column vectors
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const add = (a, b) => a.map((x, i) => x + b[i]);
  const mul = (a, k) => a.map((x) => x * k);
  const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => Math.hypot(...a);
  const unit = (a) => mul(a, 1 / norm(a));
  const rad = (d) => (d * Math.PI) / 180;
  const eye4 = () => [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  function matmul(a, b) {
    const m = new Array(16).fill(0);
    for (let r = 0; r < 4; r++) for (let c = 0; c < 4; c++) for (let k = 0; k < 4; k++) m[r * 4 + c] += a[r * 4 + k] * b[k * 4 + c];
    return m;
  }
  const apply = (m, v) => [0, 1, 2, 3].map((r) => m[r * 4] * v[0] + m[r * 4 + 1] * v[1] + m[r * 4 + 2] * v[2] + m[r * 4 + 3] * v[3]);
  const columnMajor = (m) => new Float32Array([0, 1, 2, 3].flatMap((c) => [0, 1, 2, 3].map((r) => m[r * 4 + c])));

  function directionFromAngles(azimuth, elevation) {
    const az = rad(azimuth), el = rad(elevation);
    return [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
  }

  // impasto.camera, the same framing: look_at, orthographic, perspective, frame_camera
  function lookAt(eye, forward, up) {
    const f = unit(forward);
    const r = unit(cross(f, up));
    const u = cross(r, f);
    const m = eye4();
    [r, u, mul(f, -1)].forEach((row, i) => {
      m[i * 4] = row[0]; m[i * 4 + 1] = row[1]; m[i * 4 + 2] = row[2];
      m[i * 4 + 3] = -dot(row, eye);
    });
    return m;
  }
  function orthographic(l, r, b, t, n, f) {
    const m = eye4();
    m[0] = 2 / (r - l); m[5] = 2 / (t - b); m[10] = -2 / (f - n);
    m[3] = -(r + l) / (r - l); m[7] = -(t + b) / (t - b); m[11] = -(f + n) / (f - n);
    return m;
  }
  function perspective(fovY, aspect, n, f) {
    const t = 1 / Math.tan(rad(fovY) / 2);
    const m = new Array(16).fill(0);
    m[0] = t / aspect; m[5] = t; m[10] = (f + n) / (n - f); m[11] = (2 * f * n) / (n - f); m[14] = -1;
    return m;
  }
  function resolvedCamera(camera) {
    const d = FACTS.camera_presets[camera.preset];
    const pick = (k) => (camera[k] !== undefined && camera[k] !== null ? camera[k] : d[k]);
    return { preset: camera.preset, azimuth: pick("azimuth"), elevation: pick("elevation"), fov: pick("fov"),
             orthographic: d.orthographic, distance: camera.distance ?? null, zoom: camera.zoom ?? 1, pan: camera.pan ?? [0, 0] };
  }
  function frameCamera(camera, lo, hi, size, depthMargin) {
    const c = resolvedCamera(camera);
    const center = mul(add(lo, hi), 0.5);
    const corners = [];
    for (const x of [lo[0], hi[0]]) for (const y of [lo[1], hi[1]]) for (const z of [lo[2], hi[2]]) corners.push([x, y, z]);
    const radius = Math.max(norm(sub(hi, lo)) / 2, 1e-6) + Math.abs(depthMargin);
    const toEye = directionFromAngles(c.azimuth, c.elevation);
    const right = [-Math.sin(rad(c.azimuth)), Math.cos(rad(c.azimuth)), 0];
    const forward = mul(toEye, -1);
    const up = unit(cross(right, forward));
    const aspect = size[0] / size[1];
    const pan = add(mul(right, c.pan[0]), mul(up, c.pan[1]));
    const target = add(center, pan);
    if (c.orthographic) {
      let halfW = 1e-6, halfH = 1e-6;
      for (const p of corners) {
        const rel = sub(p, center);
        halfW = Math.max(halfW, Math.abs(dot(rel, right)));
        halfH = Math.max(halfH, Math.abs(dot(rel, up)));
      }
      if (halfW / halfH < aspect) halfW = halfH * aspect; else halfH = halfW / aspect;
      halfW /= c.zoom; halfH /= c.zoom;
      const dist = 2 * radius + 1;
      const eye = add(target, mul(toEye, dist));
      const proj = orthographic(-halfW, halfW, -halfH, halfH, dist - radius * 1.05 - 1e-3, dist + radius * 1.05 + 1e-3);
      return { view: lookAt(eye, forward, up), proj, eye, forward, orthographic: true, target, unitsPerPx: (2 * halfH) / size[1],
               right, up };
    }
    const tanY = Math.tan(rad(c.fov) / 2), tanX = tanY * aspect;
    const fits = (d) => corners.every((q) => {
      const p = sub(q, add(center, mul(toEye, d)));
      const z = dot(p, forward);
      return z > 1e-6 && Math.abs(dot(p, right)) / z <= FACTS.perspective_fill * tanX && Math.abs(dot(p, up)) / z <= FACTS.perspective_fill * tanY;
    });
    let loD = 1e-3, hiD = 1e4 * radius;
    for (let i = 0; i < 80; i++) {
      const mid = Math.sqrt(loD * hiD);
      if (fits(mid)) hiD = mid; else loD = mid;
    }
    const projected = (d) => {
      const eye = add(center, mul(toEye, d));
      const near = Math.max(d - radius * 1.05, d * 1e-3, 1e-4);
      const proj = perspective(c.fov, aspect, near, d + radius * 1.05);
      const m = matmul(proj, lookAt(eye, forward, up));
      let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
      for (const q of corners) {
        const clip = apply(m, [...q, 1]);
        const w = Math.max(clip[3], 1e-9);
        minX = Math.min(minX, clip[0] / w); maxX = Math.max(maxX, clip[0] / w);
        minY = Math.min(minY, clip[1] / w); maxY = Math.max(maxY, clip[1] / w);
      }
      return { eye, proj, mid: [(minX + maxX) / 2, (minY + maxY) / 2], half: Math.max((maxX - minX) / 2, (maxY - minY) / 2) };
    };
    const framed = projected(hiD);
    const k = FACTS.perspective_fill / Math.max(framed.half, 1e-9);
    const dist = c.distance !== null ? c.distance : hiD;
    const at = projected(dist);
    const scale = k * c.zoom;
    const fit = eye4();
    fit[0] = fit[5] = scale;
    fit[3] = -scale * framed.mid[0]; fit[7] = -scale * framed.mid[1];
    const eye = add(at.eye, pan);
    return { view: lookAt(eye, forward, up), proj: matmul(fit, at.proj), eye, forward, orthographic: false, target,
             unitsPerPx: (2 * dist * tanY) / scale / size[1], right, up, framedDistance: hiD };
  }

  // ---------------------------------------------------------------- WebGL2
  const canvas = $("view");
  // (the drawing buffer kept: the frame's one-pixel read that waits for it is cheaper so, 34 against 52 ms a
  // dragged frame in headless Chromium)
  const gl = canvas.getContext("webgl2", { antialias: false, depth: false, alpha: false, preserveDrawingBuffer: true });
  const messages = [];
  function say(text) { messages.push(text); $("message").textContent = messages.join(" "); }

  function fallback(why) {
    canvas.hidden = true; $("panel").hidden = true;
    $("fallback").hidden = false;
    $("fallback-image").src = DATA.images.painting;
    $("fallback-why").textContent = why;
  }

  if (!gl) {
    fallback("This browser cannot draw the relief (it has no WebGL2): here is the painting alone.");
    window.impasto = { ready: Promise.reject(new Error("no WebGL2")), error: "no WebGL2" };
    return;
  }
  const floatTargets = !!gl.getExtension("EXT_color_buffer_float");
  const floatLinear = !!gl.getExtension("OES_texture_float_linear");
  const maxTexture = gl.getParameter(gl.MAX_TEXTURE_SIZE);
  const maxSamples = gl.getParameter(gl.MAX_SAMPLES);
  if (!floatTargets) {
    say("This browser cannot render to float textures (EXT_color_buffer_float): shadows are kept in 8 bits; " +
        "occlusion and per-pixel normals are off (normal mode shows the plane's own normal, both the displaced mesh's).");
  }

  function compile(vertex, fragment, defines) {
    const source = (name) => {
      const text = DATA.shaders[name];
      const cut = text.indexOf("\n") + 1;
      // a define is NAME (#define NAME 1) or "NAME value", as impasto.gl.programs.compose has them
      return text.slice(0, cut) + defines.map((d) => (d.includes(" ") ? `#define ${d}\n` : `#define ${d} 1\n`)).join("") + text.slice(cut);
    };
    const shader = (type, name) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, source(name));
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`${name} [${defines}]: ${gl.getShaderInfoLog(s)}`);
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, shader(gl.VERTEX_SHADER, vertex));
    gl.attachShader(p, shader(gl.FRAGMENT_SHADER, fragment));
    ["in_position", "in_normal", "in_uv", "in_grad_u", "in_grad_v"].forEach((name, i) => gl.bindAttribLocation(p, i, name));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`${vertex} + ${fragment} [${defines}]: ${gl.getProgramInfoLog(p)}`);
    return p;
  }
  const programs = new Map();
  function program(vertex, fragment, defines) {
    const key = `${vertex}|${fragment}|${[...defines].sort().join(",")}`;
    if (!programs.has(key)) programs.set(key, compile(vertex, fragment, [...defines].sort()));
    return programs.get(key);
  }
  function uniforms(p, values) {
    for (const [name, v] of Object.entries(values)) {
      const loc = gl.getUniformLocation(p, name);
      if (loc === null) continue; // declared but unused in this permutation (as set_uniform skips it)
      if (v.sampler !== undefined) gl.uniform1i(loc, v.sampler);
      else if (v.int !== undefined) gl.uniform1i(loc, v.int);
      else if (v.matrix) gl.uniformMatrix4fv(loc, false, columnMajor(v.matrix));
      else if (typeof v === "number") gl.uniform1f(loc, v);
      else if (v.length === 2) gl.uniform2fv(loc, v);
      else if (v.length === 3) gl.uniform3fv(loc, v);
      else gl.uniform4fv(loc, v);
    }
  }

  function texture(width, height, internal, format, type, data, filter) {
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texImage2D(gl.TEXTURE_2D, 0, internal, width, height, 0, format, type, data);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    return t;
  }
  const FLOAT_FILTER = floatLinear ? gl.LINEAR : gl.NEAREST;
  const FORMATS = { 1: [gl.R32F, gl.RED], 2: [gl.RG32F, gl.RG], 4: [gl.RGBA32F, gl.RGBA] };

  // read a float texture texel by texel (at texel centres, edges clamped) whatever its own filter
  const nearest = gl.createSampler();
  gl.samplerParameteri(nearest, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.samplerParameteri(nearest, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.samplerParameteri(nearest, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.samplerParameteri(nearest, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);

  const emptyVao = gl.createVertexArray();
  // a fullscreen pass over the heightfield into `targets` float textures of `components` channels (or
  // "unorm": one 8-bit channel, for values in [0, 1] where float textures cannot be rendered to); a texture
  // given as [texture, sampler] is read through that sampler
  function texelPass(fragment, defines, textures, values, components = 1, targets = 1) {
    const [w, h] = [relief.width, relief.height];
    const made = [];
    for (let i = 0; i < targets; i++) {
      made.push(components === "unorm" ? texture(w, h, gl.R8, gl.RED, gl.UNSIGNED_BYTE, null, gl.LINEAR)
                                       : texture(w, h, FORMATS[components][0], FORMATS[components][1], gl.FLOAT, null, FLOAT_FILTER));
    }
    const fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    made.forEach((t, i) => gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, gl.TEXTURE_2D, t, 0));
    gl.drawBuffers(made.map((_, i) => gl.COLOR_ATTACHMENT0 + i));
    const p = program("fullscreen.vert", fragment, defines);
    gl.useProgram(p);
    const samplerValues = {};
    const units = Object.entries(textures);
    units.forEach(([name, t], unitIndex) => {
      const [tex, sampler] = Array.isArray(t) ? t : [t, null];
      gl.activeTexture(gl.TEXTURE0 + unitIndex);
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.bindSampler(unitIndex, sampler);
      samplerValues[name] = { sampler: unitIndex };
    });
    uniforms(p, { ...samplerValues, ...values });
    gl.viewport(0, 0, w, h);
    gl.disable(gl.DEPTH_TEST); gl.disable(gl.BLEND);
    gl.bindVertexArray(emptyVao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    units.forEach((_, unitIndex) => gl.bindSampler(unitIndex, null));
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.deleteFramebuffer(fbo);
    return targets === 1 ? made[0] : made;
  }

  // ---------------------------------------------------------------- the painting and its heights
  function loadImage(src) {
    return new Promise((resolve, reject) => {
      const img = new Image();
      img.onload = () => resolve(img);
      img.onerror = () => reject(new Error(`the page's image ${src.slice(0, 40)} could not be decoded`));
      img.src = src;
    });
  }
  // an image scaled to fit the browser's largest texture, as a canvas (or the image itself)
  function fitted(img, what) {
    const k = Math.min(1, maxTexture / Math.max(img.width, img.height));
    if (k >= 1) return img;
    const c = document.createElement("canvas");
    c.width = Math.max(1, Math.floor(img.width * k)); c.height = Math.max(1, Math.floor(img.height * k));
    c.getContext("2d").drawImage(img, 0, 0, c.width, c.height);
    say(`The ${what} (${img.width}x${img.height}) is larger than this browser's textures (${maxTexture}): drawn scaled to ${c.width}x${c.height}.`);
    return c;
  }
  // the heights' 16 bits from the PNG's red and green (exact bytes: no colour management, no premultiply)
  function decodeHeights(img) {
    const t = texture(img.width, img.height, gl.RGBA8, gl.RGBA, gl.UNSIGNED_BYTE, null, gl.NEAREST);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false); // (read back as uploaded: row 0 at the top)
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, gl.RGBA, gl.UNSIGNED_BYTE, img);
    const fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, t, 0);
    const bytes = new Uint8Array(img.width * img.height * 4);
    gl.readPixels(0, 0, img.width, img.height, gl.RGBA, gl.UNSIGNED_BYTE, bytes);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.deleteFramebuffer(fbo); gl.deleteTexture(t);
    const [lo, hi] = DATA.heights.range;
    let h = new Float32Array(img.width * img.height);
    for (let i = 0; i < h.length; i++) h[i] = lo + ((hi - lo) * (bytes[4 * i] * 256 + bytes[4 * i + 1])) / 65535;
    let [w, hh] = [img.width, img.height];
    const k = Math.min(1, maxTexture / Math.max(w, hh));
    if (k < 1) { // box-filtered down to fit
      const [nw, nh] = [Math.max(1, Math.floor(w * k)), Math.max(1, Math.floor(hh * k))];
      const out = new Float32Array(nw * nh), count = new Float32Array(nw * nh);
      for (let y = 0; y < hh; y++) for (let x = 0; x < w; x++) {
        const j = Math.min(nh - 1, Math.floor((y * nh) / hh)) * nw + Math.min(nw - 1, Math.floor((x * nw) / w));
        out[j] += h[y * w + x]; count[j] += 1;
      }
      for (let j = 0; j < out.length; j++) out[j] /= count[j];
      say(`The heightfield (${w}x${hh}) is larger than this browser's textures: drawn scaled to ${nw}x${nh}.`);
      h = out; w = nw; hh = nh;
    }
    return { values: h, width: w, height: hh };
  }

  let relief = null; // the heightfield on the GPU and its passes, made once for what they depend on
  let decal = null, decalMipmaps = false;
  const mesh = new Map();

  function planeMesh(rows) {
    const aspect = DATA.painting.width / DATA.painting.height;
    const cols = Math.max(1, Math.round(rows * aspect));
    const n = (rows + 1) * (cols + 1);
    const v = new Float32Array(n * 14);
    const [gu, gv] = [FACTS.grad_u, FACTS.grad_v];
    for (let j = 0, i = 0; j <= rows; j++) for (let k = 0; k <= cols; k++, i++) {
      const u = k / cols, w = j / rows;
      v.set([(u - 0.5) * aspect, w - 0.5, 0, 0, 0, 1, u, w, ...gu, ...gv], i * 14);
    }
    const idx = new Uint32Array(rows * cols * 6);
    for (let j = 0, t = 0; j < rows; j++) for (let k = 0; k < cols; k++) {
      const a = j * (cols + 1) + k, b = a + 1, c = a + cols + 1, d = c + 1;
      idx.set([a, b, d, a, d, c], t); t += 6;
    }
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const vb = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, vb);
    gl.bufferData(gl.ARRAY_BUFFER, v, gl.STATIC_DRAW);
    [[0, 3, 0], [1, 3, 3], [2, 2, 6], [3, 3, 8], [4, 3, 11]].forEach(([loc, size, offset]) => {
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 56, offset * 4);
    });
    const ib = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ib);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, idx, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    return { vao, count: idx.length, step: [1 / cols, 1 / rows], lo: [-aspect / 2, -0.5, 0], hi: [aspect / 2, 0.5, 0] };
  }
  function meshFor(rows) {
    if (!mesh.has(rows)) mesh.set(rows, planeMesh(rows));
    return mesh.get(rows);
  }

  // `cache`'s texture for `key`, made by `make` if new; the last few used are kept (a dragged light, a
  // moved height slider), the least recently used deleted (as impasto.gl.recent.Recent)
  function recent(cache, key, make) {
    const t = cache.has(key) ? cache.get(key) : make();
    cache.delete(key);
    cache.set(key, t); // (a Map iterates in insertion order: the first is the least recently used)
    while (cache.size > FACTS.keep_recent) {
      const [old, u] = cache.entries().next().value;
      gl.deleteTexture(u); cache.delete(old);
    }
    return t;
  }

  class Relief {
    constructor(h) {
      this.width = h.width; this.height = h.height;
      let lo = Infinity, hi = -Infinity;
      for (const x of h.values) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
      this.range = [lo, hi];
      const flipped = new Float32Array(h.values.length); // texture row 0 is the bottom
      for (let y = 0; y < h.height; y++) flipped.set(h.values.subarray((h.height - 1 - y) * h.width, (h.height - y) * h.width), y * h.width);
      gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
      this.texture = texture(h.width, h.height, gl.R32F, gl.RED, gl.FLOAT, flipped, FLOAT_FILTER);
      this.gradients = new Map(); this.visibility = new Map(); this.occlusions = new Map(); this.rises = new Map();
      this.gradientMipmaps = new Set(); // the slope textures whose mipmaps are built
    }
    zMax(s) { return s.height_scale * ((s.height_scale >= 0 ? this.range[1] : this.range[0]) - s.midlevel); }
    gradient(filter) {
      if (!this.gradients.has(filter)) this.gradients.set(filter, texelPass("gradient.frag", [`FILTER_${filter.toUpperCase()}`], { u_height: this.texture }, {}, 2));
      return this.gradients.get(filter);
    }
    lightOf(s) { return s.light.kind === "point" ? s.light.position : s.light.direction; }
    // the light's visibility; with `occlusion`, the occlusion beside it (two channels: the surface's
    // SHADOWS_AND_OCCLUSION reads both at once, as the renderer's ReliefPasses.visibility does)
    visibilityOf(s, occlusion = false) {
      const aspect = DATA.painting.width / DATA.painting.height;
      const defines = (s.light.kind === "point" ? ["POINT_LIGHT"] : []).concat(occlusion ? ["WITH_OCCLUSION"] : []);
      const textures = occlusion ? { u_height: this.texture, u_occlusion: [this.occlusionOf(s), nearest] } : { u_height: this.texture };
      return recent(this.visibility, JSON.stringify([s.light, s.height_scale, s.midlevel, s.light_size, occlusion]), () =>
        texelPass("visibility.frag", defines, textures, {
          u_light: this.lightOf(s), u_height_scale: s.height_scale, u_midlevel: s.midlevel, u_aspect: aspect, u_z_max: this.zMax(s),
          u_light_radius: rad(s.light_size) / 2, u_max_steps: { int: FACTS.shadow_max_steps } }, occlusion ? 2 : floatTargets ? 1 : "unorm"));
    }
    occlusionOf(s) {
      const sign = s.height_scale >= 0 ? 1 : -1;
      if (!this.rises.has(sign)) {
        this.rises.set(sign, texelPass("occlusion_horizons.frag", [FACTS.occlusion_offsets_define], { u_height: [this.texture, nearest] },
                                       { u_sign: sign }, 4, 2));
      }
      const [r0, r1] = this.rises.get(sign);
      return recent(this.occlusions, s.height_scale, () =>
        texelPass("occlusion.frag", [], { u_rises0: r0, u_rises1: r1 }, { u_height_scale: s.height_scale }));
    }
  }

  // ---------------------------------------------------------------- drawing (impasto.gl.Renderer.draw)
  const srgbToLinear = (c) => (c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4));
  const targets = new Map();
  function target(size, samples) {
    const key = `${size}|${samples}`;
    if (targets.has(key)) return targets.get(key);
    for (const [k, old] of targets) { // one target besides the window's: a snapshot's size
      if (targets.size < 2) break;
      [old.fbo, old.resolve].forEach((f) => f && gl.deleteFramebuffer(f));
      old.buffers.forEach((b) => gl.deleteRenderbuffer(b)); gl.deleteTexture(old.color);
      targets.delete(k);
    }
    const [w, h] = size;
    const color = texture(w, h, gl.SRGB8_ALPHA8, gl.RGBA, gl.UNSIGNED_BYTE, null, gl.LINEAR);
    const t = { color, buffers: [] };
    const depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
    t.buffers.push(depth);
    t.fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, t.fbo);
    if (samples > 1) {
      gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples, gl.DEPTH_COMPONENT24, w, h);
      const msaa = gl.createRenderbuffer();
      gl.bindRenderbuffer(gl.RENDERBUFFER, msaa);
      gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples, gl.SRGB8_ALPHA8, w, h);
      t.buffers.push(msaa);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, msaa);
      t.resolve = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, t.resolve);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, color, 0);
      gl.bindFramebuffer(gl.FRAMEBUFFER, t.fbo);
    } else {
      gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, w, h);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, color, 0);
    }
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    targets.set(key, t);
    return t;
  }

  const pixelNormals = (s) => s.mode === "normal" || s.mode === "both";
  const displaced = (s) => s.mode === "displacement" || s.mode === "both";
  function flatEquivalent(s) {
    const c = resolvedCamera(s.camera);
    if (!(c.orthographic && c.elevation === 90 && s.wireframe === "off" && s.light.kind !== "point" && s.mode !== "displacement")) return s;
    return merged(s, { mode: pixelNormals(s) ? "normal" : "texture", grid: 1 });
  }
  function magnified(s, size) {
    const c = resolvedCamera(s.camera);
    if (!(c.orthographic && c.elevation === 90 && c.azimuth === -90 && c.zoom >= 1)) return false;
    return Math.min(size[0] / DATA.painting.width, size[1] / DATA.painting.height) >= 1 &&
           Math.min(size[0] / relief.width, size[1] / relief.height) >= 1;
  }
  function viewOf(s, size) {
    const m = meshFor(s.grid ?? FACTS.default_grid);
    const [loH, hiH] = relief.range;
    const margin = Math.abs(s.height_scale) * Math.max(Math.abs(loH - s.midlevel), Math.abs(hiH - s.midlevel));
    return frameCamera(s.camera, m.lo, m.hi, size, margin);
  }

  // draw `settings` into a target of `size`; returns the target (its colour texture resolved)
  function draw(settings, size) {
    const s = flatEquivalent(settings);
    const shadows = s.shadows && s.mode !== "texture";
    const occluded = s.occlusion && s.mode !== "texture" && floatTargets;
    const normals = pixelNormals(s) && floatTargets;
    const view = viewOf(s, size);
    const m = meshFor(s.grid ?? FACTS.default_grid);
    const slope = normals ? relief.gradient(s.normal_filter) : null;
    const together = shadows && occluded; // both from one texture (SHADOWS_AND_OCCLUSION)
    const visibility = shadows ? relief.visibilityOf(s, together) : null;
    const occlusion = occluded && !together ? relief.occlusionOf(s) : null;
    if (!magnified(s, size) && !decalMipmaps) { // mipmaps when a view first minifies (the renderer's rule)
      gl.bindTexture(gl.TEXTURE_2D, decal);
      gl.generateMipmap(gl.TEXTURE_2D);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
      decalMipmaps = true;
    }
    if (slope && decalMipmaps && !relief.gradientMipmaps.has(slope)) {
      gl.bindTexture(gl.TEXTURE_2D, slope);
      gl.generateMipmap(gl.TEXTURE_2D);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
      relief.gradientMipmaps.add(slope);
    }
    const samples = s.samples > 1 ? Math.min(s.samples, maxSamples) : 1;
    const t = target(size, samples);
    gl.bindFramebuffer(gl.FRAMEBUFFER, t.fbo);
    gl.viewport(0, 0, size[0], size[1]);
    const bg = s.background.map(srgbToLinear);
    gl.clearColor(bg[0], bg[1], bg[2], 1);
    gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST); gl.depthFunc(gl.LEQUAL); gl.disable(gl.CULL_FACE); gl.disable(gl.BLEND);
    const defines = [];
    if (displaced(s)) defines.push("DISPLACED");
    if (normals) { defines.push("PIXEL_NORMALS"); if (s.normal_filter === "paper") defines.push("FILTER_PAPER"); }
    if (s.light.kind === "point") defines.push("POINT_LIGHT");
    if (view.orthographic) defines.push("ORTHOGRAPHIC");
    if (s.shading === "normals") defines.push("SHADING_NORMALS");
    if (together) defines.push("SHADOWS_AND_OCCLUSION");
    else if (shadows) defines.push("SHADOWS");
    else if (occluded) defines.push("OCCLUSION");
    const p = program("surface.vert", "surface.frag", defines);
    gl.useProgram(p);
    const bind = (unitIndex, tex) => { gl.activeTexture(gl.TEXTURE0 + unitIndex); gl.bindTexture(gl.TEXTURE_2D, tex); };
    bind(0, relief.texture); bind(1, decal);
    if (slope) bind(2, slope);
    if (visibility) bind(3, visibility);
    if (occlusion) bind(4, occlusion);
    const mat = s.material;
    uniforms(p, {
      u_view_proj: { matrix: matmul(view.proj, view.view) }, u_height: { sampler: 0 }, u_height_scale: s.height_scale,
      u_midlevel: s.midlevel, u_vertex_step: m.step, u_decal: { sampler: 1 }, u_gradient: { sampler: 2 }, u_visibility: { sampler: 3 },
      u_shading: { sampler: 3 }, u_occlusion: { sampler: 4 }, u_ambient: mat.ambient, u_diffuse: mat.diffuse, u_specular: mat.specular, u_shininess: mat.shininess,
      u_blend: mat.blend, u_unpainted: mat.unpainted, u_light: relief.lightOf(s),
      u_eye: view.orthographic ? mul(view.forward, -1) : view.eye,
    });
    gl.bindVertexArray(m.vao);
    gl.drawElements(gl.TRIANGLES, m.count, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
    if (t.resolve) {
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, t.fbo);
      gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, t.resolve);
      gl.blitFramebuffer(0, 0, size[0], size[1], 0, 0, size[0], size[1], gl.COLOR_BUFFER_BIT, gl.NEAREST);
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    return { target: t, view };
  }

  // the drawn picture to the window: the sRGB texture decoded on sampling, encoded again by present.frag
  function present(t, size) { // (size: the window's; the picture is stretched over it)
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.disable(gl.DEPTH_TEST);
    const p = program("fullscreen.vert", "present.frag", []);
    gl.useProgram(p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, t.color);
    uniforms(p, { u_image: { sampler: 0 }, u_origin: [0, 0], u_window: [size[0], size[1]] });
    gl.bindVertexArray(emptyVao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }

  function pixelsOf(t, size) {
    gl.bindFramebuffer(gl.FRAMEBUFFER, t.resolve || t.fbo);
    const bytes = new Uint8Array(size[0] * size[1] * 4);
    gl.readPixels(0, 0, size[0], size[1], gl.RGBA, gl.UNSIGNED_BYTE, bytes);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    return bytes;
  }
  function pngOf(bytes, size) {
    const c = document.createElement("canvas");
    c.width = size[0]; c.height = size[1];
    const ctx = c.getContext("2d");
    const image = ctx.createImageData(size[0], size[1]);
    const row = size[0] * 4;
    for (let y = 0; y < size[1]; y++) image.data.set(bytes.subarray((size[1] - 1 - y) * row, (size[1] - y) * row), y * row);
    ctx.putImageData(image, 0, 0);
    return c.toDataURL("image/png");
  }

  // ---------------------------------------------------------------- the view, the controls, the URL
  let current = clone(PAGE);
  let dragging = false, frameTimes = [];
  function fromHash() {
    if (location.hash.length < 2) return {};
    let raw;
    try { raw = JSON.parse(decodeURIComponent(location.hash.slice(1))); } catch (e) { say("The link's view could not be read."); return {}; }
    const { view, ignored } = checkedView(raw);
    if (ignored.length) say(`The link's ${ignored.join(", ")} ${ignored.length > 1 ? "were" : "was"} ignored (not a setting a link may change, or out of range).`);
    return view;
  }
  // A link changes only what the page's own links write (toHash), each value checked against the ranges
  // impasto's settings files are checked against (DATA.facts.ranges): a crafted link cannot ask for a mesh
  // that freezes the tab, or a number that makes no picture.
  function checkedView(raw) {
    const R = DATA.facts.ranges, view = {}, ignored = [];
    const within = (v, key) => typeof v === "number" && Number.isFinite(v) && v >= R[key][0] && v <= R[key][1];
    const vector = (v, n, key) => Array.isArray(v) && v.length === n && v.every((x) => within(x, key));
    const checks = {
      mode: (v) => DATA.facts.modes.includes(v),
      height_scale: (v) => within(v, "height_scale"),
      shadows: (v) => typeof v === "boolean",
      occlusion: (v) => typeof v === "boolean",
      light_size: (v) => within(v, "light_size"),
      // (a light of another kind than the page's replaces it, so it must bring its own direction or position)
      light: (v) => v && typeof v === "object" && !Array.isArray(v)
        && (!v.kind || v.kind === PAGE.light.kind || v[v.kind === "point" ? "position" : "direction"] !== undefined)
        && Object.keys(v).every((k) => ({
        kind: (x) => x === "directional" || x === "point",
        direction: (x) => vector(x, 3, "position") && norm(x) > 1e-9,
        position: (x) => vector(x, 3, "position"),
      }[k] || (() => false))(v[k])),
      camera: (v) => v && typeof v === "object" && !Array.isArray(v) && Object.keys(v).every((k) => ({
        preset: (x) => Object.keys(DATA.facts.camera_presets).includes(x),
        azimuth: (x) => within(x, "azimuth"), elevation: (x) => within(x, "elevation"),
        distance: (x) => x === null || (within(x, "distance") && x > 0), fov: (x) => within(x, "fov") && x > 0,
        zoom: (x) => within(x, "zoom"), pan: (x) => vector(x, 2, "position") || vector(x, 3, "position"),
      }[k] || (() => false))(v[k])),
      material: (v) => v && typeof v === "object" && !Array.isArray(v) && Object.keys(v).every((k) => k === "blend" && within(v[k], "blend")),
    };
    if (!raw || typeof raw !== "object" || Array.isArray(raw)) return { view, ignored: ["view"] };
    for (const [k, v] of Object.entries(raw)) {
      if (checks[k] && checks[k](v)) view[k] = v; else ignored.push(k);
    }
    return { view, ignored };
  }
  function toHash() {
    const keep = {};
    for (const k of ["mode", "height_scale", "shadows", "occlusion", "light_size", "light", "camera"]) {
      if (JSON.stringify(current[k]) !== JSON.stringify(PAGE[k])) keep[k] = current[k];
    }
    if (current.material.blend !== PAGE.material.blend) keep.material = { blend: current.material.blend };
    const hash = Object.keys(keep).length ? "#" + encodeURIComponent(JSON.stringify(keep)) : "";
    if (hash !== location.hash) history.replaceState(null, "", hash || location.pathname + location.search);
  }
  function syncPanel() {
    $("mode").value = current.mode;
    $("height_scale").max = Math.max(0.2, Math.abs(PAGE.height_scale) * 4, Math.abs(current.height_scale)); // (before the value)
    $("height_scale").value = current.height_scale;
    $("shadows").checked = current.shadows;
    $("occlusion").checked = current.occlusion;
    $("lighting").checked = current.material.blend === 0;
    $("light_size").value = current.light_size;
  }

  let pending = null;
  const onePixel = new Uint8Array(4);
  function windowSize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    return [w, h];
  }
  function frame() {
    pending = null;
    const size = windowSize();
    const t0 = performance.now();
    // while the pointer drags, the viewer's quick frame (smaller, no multisampling, a coarser grid),
    // stretched over the window; the full one when it stops
    let s = current, drawn = size;
    if (dragging) {
      drawn = size.map((x) => Math.max(1, Math.floor(x / FACTS.drag_downscale)));
      s = merged(current, { samples: 1, grid: Math.min(current.grid ?? FACTS.default_grid, FACTS.drag_grid) });
    }
    const { target: t } = draw(s, drawn);
    present(t, size);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, onePixel); // waits for the frame (finish() need not)
    frameTimes.push(performance.now() - t0);
    if (frameTimes.length > 30) frameTimes.shift();
    $("status").textContent = `${frameTimes[frameTimes.length - 1].toFixed(0)} ms a frame`;
  }
  function redraw() { if (!pending) pending = requestAnimationFrame(frame); }
  function set(changes, fromUser = true) {
    current = merged(current, changes);
    syncPanel();
    if (fromUser) toHash();
    redraw();
  }

  // the light under the pointer, on the hemisphere over the window (as RTI viewers place it)
  let lastView = null;
  function lightAt(x, y) {
    const r = canvas.getBoundingClientRect();
    const half = Math.min(r.width, r.height) / 2;
    let px = (x - r.left - r.width / 2) / half, py = -(y - r.top - r.height / 2) / half;
    const d = Math.hypot(px, py);
    if (d > 0.999) { px *= 0.999 / d; py *= 0.999 / d; }
    const view = lastView || viewOf(current, windowSize());
    const flat = (v) => { const w = [v[0], v[1], 0]; return norm(w) > 1e-9 ? unit(w) : [0, 1, 0]; };
    const right = flat(view.right), up = flat(cross([0, 0, 1], right));
    const z = Math.sqrt(Math.max(0, 1 - px * px - py * py));
    return { kind: "directional", direction: unit(add(add(mul(right, px), mul(up, py)), [0, 0, z])) };
  }
  const pointers = new Map();
  let gesture = null;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    lastView = viewOf(current, windowSize());
    const kind = pointers.size >= 2 ? "pinch" : e.button === 2 || e.shiftKey ? "orbit" : e.button === 1 || e.ctrlKey || e.metaKey ? "pan" : "light";
    gesture = { kind, x: e.clientX, y: e.clientY, camera: resolvedCamera(current.camera), spread: null };
    dragging = true;
    if (kind === "light") set({ light: lightAt(e.clientX, e.clientY) });
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!pointers.has(e.pointerId) || !gesture) return;
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    const dx = e.clientX - gesture.x, dy = e.clientY - gesture.y;
    const c = gesture.camera;
    if (gesture.kind === "light") set({ light: lightAt(e.clientX, e.clientY) });
    else if (gesture.kind === "orbit") {
      const preset = c.preset === "top" ? "oblique" : c.preset; // the top view is orthographic: orbit in perspective
      set({ camera: { preset, azimuth: c.azimuth - dx * 0.3, elevation: Math.max(5, Math.min(89.9, c.elevation + dy * 0.3)), zoom: c.zoom, pan: c.pan } });
    } else if (gesture.kind === "pan") {
      const k = lastView.unitsPerPx * (window.devicePixelRatio || 1);
      set({ camera: { pan: [c.pan[0] - dx * k, c.pan[1] + dy * k] } });
    } else if (gesture.kind === "pinch" && pointers.size >= 2) { // two fingers: spread zooms, moving pans
      const [a, b] = [...pointers.values()];
      const spread = Math.hypot(a[0] - b[0], a[1] - b[1]);
      const mid = [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2];
      if (gesture.spread === null) { gesture.spread = spread; gesture.mid = mid; }
      const k = lastView.unitsPerPx * (window.devicePixelRatio || 1);
      set({ camera: { zoom: Math.max(1e-3, Math.min(1e3, c.zoom * (spread / Math.max(gesture.spread, 1)))),
                      pan: [c.pan[0] - (mid[0] - gesture.mid[0]) * k, c.pan[1] + (mid[1] - gesture.mid[1]) * k] } });
    }
  });
  const release = (e) => {
    pointers.delete(e.pointerId);
    if (pointers.size === 0) { gesture = null; dragging = false; redraw(); }
  };
  canvas.addEventListener("pointerup", release);
  canvas.addEventListener("pointercancel", release);
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const c = resolvedCamera(current.camera);
    set({ camera: { zoom: Math.max(1e-3, Math.min(1e3, c.zoom * Math.exp(-e.deltaY * 0.0015))) } });
  }, { passive: false });

  const presets = ["top", "oblique", "grazing"];
  window.addEventListener("keydown", (e) => {
    if (e.target.tagName === "INPUT" || e.target.tagName === "SELECT") return;
    const modes = { 1: "texture", 2: "normal", 3: "displacement", 4: "both" };
    if (modes[e.key]) set({ mode: modes[e.key] });
    else if (e.key === "s") set({ shadows: !current.shadows });
    else if (e.key === "o") set({ occlusion: !current.occlusion });
    else if (e.key === "l") set({ material: { blend: current.material.blend === 0 ? PAGE.material.blend || 1 : 0 } });
    else if (e.key === "c") set({ camera: { preset: presets[(presets.indexOf(current.camera.preset) + 1) % 3] } });
    else if (e.key === "r") reset();
    else if (e.key === "h") togglePanel();
    else if (e.key === "f") fullscreen();
  });
  function reset() { current = clone(PAGE); syncPanel(); toHash(); redraw(); }
  function togglePanel() { $("panel").hidden = !$("panel").hidden; $("show").hidden = !$("panel").hidden; }
  function fullscreen() { if (document.fullscreenElement) document.exitFullscreen(); else document.documentElement.requestFullscreen?.(); }
  $("mode").addEventListener("change", (e) => set({ mode: e.target.value }));
  $("height_scale").addEventListener("input", (e) => set({ height_scale: Number(e.target.value) }));
  $("light_size").addEventListener("input", (e) => set({ light_size: Number(e.target.value) }));
  $("shadows").addEventListener("change", (e) => set({ shadows: e.target.checked }));
  $("occlusion").addEventListener("change", (e) => set({ occlusion: e.target.checked }));
  $("lighting").addEventListener("change", (e) => set({ material: { blend: e.target.checked ? 0 : PAGE.material.blend || 1 } }));
  document.querySelectorAll("[data-rake]").forEach((b) => b.addEventListener("click", () =>
    set({ light: { kind: "directional", direction: directionFromAngles(Number(b.dataset.rake), 15) } })));
  document.querySelectorAll("[data-camera]").forEach((b) => b.addEventListener("click", () => set({ camera: { preset: b.dataset.camera } })));
  $("reset").addEventListener("click", reset);
  $("fullscreen").addEventListener("click", fullscreen);
  $("hide").addEventListener("click", togglePanel);
  $("show").addEventListener("click", togglePanel);
  window.addEventListener("resize", redraw);
  window.addEventListener("hashchange", () => { current = merged(PAGE, fromHash()); syncPanel(); redraw(); });

  // ---------------------------------------------------------------- start, and the page's API
  let readyResolve, readyReject;
  const ready = new Promise((resolve, reject) => { readyResolve = resolve; readyReject = reject; });
  window.impasto = {
    ready,
    /** The settings the page shows now (the settings files' keys). */
    settings: () => clone(current),
    /** Change the view: any keys of a settings file; missing keys keep what is shown. */
    set: (changes) => set(changes),
    /** A PNG data URL of exactly settings.size pixels (the painting's size without one), drawn offscreen
        with the page's settings under `settings`. */
    snapshot: async (settings) => {
      await ready;
      const s = merged(PAGE, settings || {});
      const size = s.size || [DATA.painting.width, DATA.painting.height];
      const { target: t } = draw(s, size);
      return pngOf(pixelsOf(t, size), size);
    },
    /** The last frames' times, ms (each waited for). */
    frameTime: () => frameTimes.slice(),
    messages,
  };

  Promise.all([loadImage(DATA.images.painting), loadImage(DATA.images.height)]).then(([paintingImage, heightImage]) => {
    relief = new Relief(decodeHeights(heightImage));
    const img = fitted(paintingImage, "painting");
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, true);
    gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
    decal = texture(img.width, img.height, gl.SRGB8_ALPHA8, gl.RGBA, gl.UNSIGNED_BYTE, img, gl.LINEAR);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    current = merged(PAGE, fromHash());
    syncPanel();
    if (window.innerWidth < 640) togglePanel(); // a phone: the painting first, the panel a tap away
    frame();
    readyResolve(true);
  }).catch((err) => {
    fallback(`The relief could not be drawn: ${err.message}`);
    readyReject(err);
  });
})();
