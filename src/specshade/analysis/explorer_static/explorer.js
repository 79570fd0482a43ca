// specshade lobe explorer: draws the library's data with WebGL 2. Every lobe, scene, camera,
// light and measurement comes from the JSON that specshade embedded in this page; this script
// only compiles the shaders it was given, uploads the arrays and draws.
"use strict";

(function () {
  const DATA = JSON.parse(document.getElementById("specshade-data").textContent);
  const VIEWS = ["approximation", "exact", "error"];
  const SCALES = [1, 2, 4, 8, 16, 32, 64, 255];
  const $ = (id) => document.getElementById(id);
  const messages = [];

  // ---------------------------------------------------------------- state and the URL

  function choice(value, valid, what) {
    if (valid.includes(value)) return value;
    messages.push(`unknown ${what} '${value}'; valid ${what}s are: ${valid.join(", ")}`);
    return null;
  }

  function parseState(search) {
    const query = new URLSearchParams(search);
    const d = DATA.defaults;
    const state = { method: d.method, n: d.n, scene: d.scene, view: d.view, scale: d.scale,
                    option: null };
    if (query.has("method")) {
      // Method names ignore case and separators, as specshade's registry does.
      const key = (name) => name.toLowerCase().replace(/[^a-z0-9]/g, "");
      const asked = query.get("method");
      const found = DATA.method_names.find((name) => key(name) === key(asked));
      state.method = choice(found || asked, DATA.method_names, "method") || d.method;
    }
    if (query.has("scene")) {
      state.scene = choice(query.get("scene"), DATA.scene_names, "scene") || d.scene;
    }
    if (query.has("view")) state.view = choice(query.get("view"), VIEWS, "view") || d.view;
    if (query.has("scale")) {
      const scale = Number(query.get("scale"));
      if (SCALES.includes(scale)) state.scale = scale;
      else messages.push(`scale = '${query.get("scale")}' must be one of ${SCALES.join(", ")}`);
    }
    const method = DATA.methods[state.method];
    const [low, high] = method.n_range;
    if (query.has("n")) {
      const n = Number(query.get("n"));
      if (query.get("n").trim() !== "" && Number.isFinite(n) && n >= low && n <= high) {
        state.n = n;
      } else {
        messages.push(`n = '${query.get("n")}' is outside [${low}, ${high}] for method ` +
                      `${state.method}`);
      }
    }
    state.n = Math.min(Math.max(state.n, low), high);
    if (method.option) {
      state.option = method.default_option;
      if (query.has(method.option)) {
        const value = Number(query.get(method.option));
        if (method.option_values.includes(value)) state.option = value;
        else messages.push(`${method.option} = '${query.get(method.option)}' must be one of ` +
                           method.option_values.join(", "));
      }
    }
    return state;
  }

  function stateSearch(state) {
    const query = new URLSearchParams();
    query.set("method", state.method);
    query.set("n", String(state.n));
    query.set("scene", state.scene);
    query.set("view", state.view);
    if (state.view === "error") query.set("scale", String(state.scale));
    const method = DATA.methods[state.method];
    if (method.option) query.set(method.option, String(state.option));
    return "?" + query.toString();
  }

  function showMessages() {
    const box = $("message");
    box.hidden = messages.length === 0;
    box.textContent = messages.join(". ");
    for (const message of messages) console.warn("specshade explorer: " + message);
  }

  // ---------------------------------------------------------------- WebGL

  const canvas = $("frame");
  const gl = canvas.getContext("webgl2", { antialias: false, preserveDrawingBuffer: true,
                                           alpha: false, depth: true });

  function decode(base64, Type) {
    const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
    return new Type(bytes.buffer);
  }

  function compile(kind, source) {
    const shader = gl.createShader(kind);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
      throw new Error("specshade explorer: shader does not compile: " +
                      gl.getShaderInfoLog(shader));
    }
    return shader;
  }

  function link(vertexSource, fragmentSource) {
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl.VERTEX_SHADER, vertexSource));
    gl.attachShader(program, compile(gl.FRAGMENT_SHADER, fragmentSource));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
      throw new Error("specshade explorer: program does not link: " +
                      gl.getProgramInfoLog(program));
    }
    return program;
  }

  function variantOf(state) {
    const method = DATA.methods[state.method];
    return method.variants[method.option ? String(state.option) : ""];
  }

  const programs = new Map();
  const textures = new Map();

  function lobeTextures(variantKey, lobe) {
    // Each table of the lobe (lut's, the fitted families' constants): R32F, nearest, read
    // by texelFetch (no filtering, no mipmaps). Keyed by method and option: two lobes may
    // name their tables alike.
    const bound = [];
    for (const [sampler, table] of Object.entries(lobe.textures)) {
      const key = variantKey + ":" + sampler;
      let texture = textures.get(key);
      if (!texture) {
        texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.R32F, table.width, table.height, 0, gl.RED,
                      gl.FLOAT, decode(table.base64, Float32Array));
        for (const parameter of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) {
          gl.texParameteri(gl.TEXTURE_2D, parameter, gl.NEAREST);
        }
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
        textures.set(key, texture);
      }
      bound.push([sampler, texture]);
    }
    return bound;
  }

  function programsFor(state) {
    const key = state.method + "|" + state.option;
    let entry = programs.get(key);
    if (!entry) {
      const lobe = variantOf(state).lobe;
      const frame = DATA.shaders.frame;
      const plot = DATA.shaders.plot;
      entry = {
        frame: link(frame.vertex, frame.fragment_prefix + DATA.exact.code + lobe.code +
                    frame.fragment_suffix),
        plot: link(plot.vertex, plot.fragment_prefix + lobe.code + plot.fragment_suffix),
        textures: lobeTextures(key, lobe),
        code: lobe.code,
      };
      programs.set(key, entry);
    }
    return entry;
  }

  function bindTextures(program, bound) {
    bound.forEach(([sampler, texture], unit) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D, texture);
      gl.uniform1i(gl.getUniformLocation(program, sampler), unit);
    });
  }

  // ---------------------------------------------------------------- scenes

  const sceneBuffers = new Map();

  function sceneBuffer(name) {
    // Every triangle's corners with position, normal and plane normal (world coordinates),
    // un-indexed so that the plane normal reaches the fragment shader, as specshade.gl does.
    let buffer = sceneBuffers.get(name);
    if (buffer) return buffer;
    const g = DATA.scenes[name].geometry;
    const positions = decode(g.positions, Float32Array);
    const normals = decode(g.normals, Float32Array);
    const planes = decode(g.plane_normals, Float32Array);
    const triangles = decode(g.triangles, g.index_bytes === 2 ? Uint16Array : Uint32Array);
    const corners = new Float32Array(g.face_count * 3 * 9);
    for (let face = 0; face < g.face_count; ++face) {
      for (let k = 0; k < 3; ++k) {
        const vertex = triangles[3 * face + k];
        const at = (3 * face + k) * 9;
        for (let c = 0; c < 3; ++c) {
          corners[at + c] = positions[3 * vertex + c];
          corners[at + 3 + c] = normals[3 * vertex + c];
          corners[at + 6 + c] = planes[3 * face + c];
        }
      }
    }
    buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, corners, gl.STATIC_DRAW);
    sceneBuffers.set(name, buffer);
    return buffer;
  }

  function drawFrame(state, entry) {
    const scene = DATA.scenes[state.scene];
    canvas.width = scene.width;
    canvas.height = scene.height;
    canvas.style.width = scene.width + "px";
    canvas.style.height = scene.height + "px";
    const program = entry.frame;
    gl.useProgram(program);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, scene.width, scene.height);
    gl.disable(gl.BLEND);
    gl.disable(gl.CULL_FACE);
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.frontFace(gl.CCW);
    // The background, sRGB-encoded as the surface is (black in the built-in scenes).
    const background = scene.background.map(srgb);
    gl.clearColor(background[0], background[1], background[2], 1.0);
    gl.clearDepth(1.0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);

    const buffer = sceneBuffer(state.scene);
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    [["position", 0], ["normal", 12], ["plane_normal", 24]].forEach(([name, offset]) => {
      const location = gl.getAttribLocation(program, name);
      if (location >= 0) {
        gl.enableVertexAttribArray(location);
        gl.vertexAttribPointer(location, 3, gl.FLOAT, false, 36, offset);
      }
    });
    const faceCenter = gl.getAttribLocation(program, "face_center");
    if (faceCenter >= 0) {
      gl.disableVertexAttribArray(faceCenter);
      gl.vertexAttrib3f(faceCenter, 0, 0, 0);
    }
    const u = (name) => gl.getUniformLocation(program, name);
    const view = orbit.eye ? orbitCamera(scene) : { matrix: scene.world_to_clip, eye: scene.eye };
    gl.uniformMatrix4fv(u("world_to_clip"), false, new Float32Array(view.matrix));
    gl.uniform3fv(u("eye"), view.eye);
    gl.uniform3fv(u("ambient"), scene.ambient);
    gl.uniform1i(u("phong_lobe"), 0);
    gl.uniform1i(u("normalize_energy"), 0);
    gl.uniform1i(u("light_count"), scene.lights.length);
    scene.lights.forEach((light, i) => {
      gl.uniform1i(u(`light_kind[${i}]`), light.kind);
      gl.uniform3fv(u(`light_vector[${i}]`), light.vector);
      gl.uniform3fv(u(`light_strength[${i}]`), light.strength);
    });
    gl.uniform1i(u("view_mode"), VIEWS.indexOf(state.view));
    gl.uniform1f(u("error_scale"), state.scale / 255);
    bindTextures(program, entry.textures);
    const range = DATA.methods[state.method].n_range;
    for (const draw of scene.geometry.draws) {
      const material = scene.geometry.materials[draw.material];
      const n = material.exponent === null ? state.n : material.exponent;
      gl.uniform3fv(u("diffuse"), material.diffuse);
      gl.uniform3fv(u("specular"), material.specular);
      gl.uniform1f(u("normalization"), (n + 8) / 8);
      gl.uniform1f(u("lobe_n"), Math.min(Math.max(n, range[0]), range[1]));
      gl.drawArrays(gl.TRIANGLES, draw.first_face * 3, draw.face_count * 3);
    }
    const labels = $("labels");
    labels.textContent = "";
    for (const label of scene.labels) {
      const div = document.createElement("div");
      div.textContent = label.text;
      div.style.left = label.x + "px";
      div.style.top = label.y + "px";
      labels.appendChild(div);
    }
  }

  // ---------------------------------------------------------------- orbiting the camera

  // Dragging moves the eye around the target (the lights stay where they are in the world);
  // until then, and after "back to the reference view", the frame uses specshade's own
  // world-to-clip matrix, the software renderer's camera.
  const orbit = { eye: null, scene: null };

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                           a[0] * b[1] - a[1] * b[0]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const unit = (a) => scale(a, 1 / Math.sqrt(dot(a, a)));

  function rotate(v, axis, angle) {
    // Rodrigues' rotation of v about the unit axis.
    const c = Math.cos(angle), s = Math.sin(angle);
    const k = cross(axis, v), d = dot(axis, v) * (1 - c);
    return [v[0] * c + k[0] * s + axis[0] * d, v[1] * c + k[1] * s + axis[1] * d,
            v[2] * c + k[2] * s + axis[2] * d];
  }

  function orbitCamera(scene) {
    // The software renderer's projection (specshade.render.gl_renderer.world_to_clip) for the
    // orbited eye, with the depth range widened to keep the scene between the planes.
    const eye = orbit.eye, target = scene.target, up = unit(scene.up);
    const forward = unit(sub(target, eye));
    const right = unit(cross(forward, up));
    const trueUp = cross(right, forward);
    const rows = [right, trueUp, scale(forward, -1)];
    const s_y = 1 / Math.tan(scene.field_of_view * Math.PI / 360);
    const s_x = s_y / (scene.width / scene.height);
    const near = 0.5 * scene.near_far[0], far = 2 * scene.near_far[1];
    const view = [];  // 3x4, world to eye coordinates
    for (const row of rows) view.push([row[0], row[1], row[2], -dot(row, eye)]);
    const clip = [];  // 4x4, world to clip coordinates
    const a = -(far + near) / (far - near), b = -2 * far * near / (far - near);
    clip[0] = [s_x * view[0][0], s_x * view[0][1], s_x * view[0][2], s_x * view[0][3]];
    clip[1] = [s_y * view[1][0], s_y * view[1][1], s_y * view[1][2], s_y * view[1][3]];
    clip[2] = [a * view[2][0], a * view[2][1], a * view[2][2], a * view[2][3] + b];
    clip[3] = [-view[2][0], -view[2][1], -view[2][2], -view[2][3]];
    const matrix = [];
    for (let column = 0; column < 4; ++column) {
      for (let r = 0; r < 4; ++r) matrix.push(clip[r][column]);
    }
    return { matrix, eye };
  }

  function startOrbit() {
    let last = null;
    canvas.addEventListener("pointerdown", (event) => {
      last = [event.clientX, event.clientY];
      canvas.setPointerCapture(event.pointerId);
    });
    canvas.addEventListener("pointerup", () => { last = null; });
    canvas.addEventListener("pointermove", (event) => {
      if (!last || current.scene === "plot") return;
      const scene = DATA.scenes[current.scene];
      if (orbit.scene !== current.scene) orbit.eye = null;
      const eye = orbit.eye || scene.eye;
      const up = unit(scene.up);
      let offset = sub(eye, scene.target);
      offset = rotate(offset, up, -(event.clientX - last[0]) * 0.01);
      const right = unit(cross(up, offset));
      const tilted = rotate(offset, right, (event.clientY - last[1]) * 0.01);
      // Not over the pole: the up direction must stay off the viewing direction.
      if (Math.abs(dot(unit(tilted), up)) < 0.98) offset = tilted;
      orbit.eye = [scene.target[0] + offset[0], scene.target[1] + offset[1],
                   scene.target[2] + offset[2]];
      orbit.scene = current.scene;
      last = [event.clientX, event.clientY];
      render(current, false);
    });
    $("reset-view").addEventListener("click", () => {
      orbit.eye = null;
      render(current, false);
    });
  }

  function srgb(value) {
    // The sRGB transfer function of specshade.render.image (for the clear colour).
    if (!(value > 0)) return 0;
    if (value >= 1) return 1;
    return value <= 0.0031308 ? 12.92 * value : 1.055 * Math.pow(value, 1 / 2.4) - 0.055;
  }

  // ---------------------------------------------------------------- the lobe on the GPU

  let sampleTarget = null;

  function sampleLobe(entry, n, tLow, tHigh, samples) {
    // The method's shader at `samples` values of t, each result's float32 bits in RGBA8.
    if (!sampleTarget || sampleTarget.samples !== samples) {
      const texture = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, texture);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, samples, 1, 0, gl.RGBA, gl.UNSIGNED_BYTE, null);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      const framebuffer = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
      const corners = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, corners);
      gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
      sampleTarget = { samples, framebuffer, corners };
    }
    const program = entry.plot;
    gl.useProgram(program);
    gl.bindFramebuffer(gl.FRAMEBUFFER, sampleTarget.framebuffer);
    gl.viewport(0, 0, samples, 1);
    gl.disable(gl.DEPTH_TEST);
    gl.bindBuffer(gl.ARRAY_BUFFER, sampleTarget.corners);
    const location = gl.getAttribLocation(program, "corner");
    gl.enableVertexAttribArray(location);
    gl.vertexAttribPointer(location, 2, gl.FLOAT, false, 8, 0);
    const u = (name) => gl.getUniformLocation(program, name);
    gl.uniform1f(u("lobe_n"), n);
    gl.uniform1f(u("t_low"), tLow);
    gl.uniform1f(u("t_high"), tHigh);
    gl.uniform1i(u("samples"), samples);
    bindTextures(program, entry.textures);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    const bytes = new Uint8Array(samples * 4);
    gl.readPixels(0, 0, samples, 1, gl.RGBA, gl.UNSIGNED_BYTE, bytes);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.disableVertexAttribArray(location);
    const values = new Float32Array(bytes.buffer);
    const t = new Float64Array(samples);
    // The t the shader computed, in float32 as it did.
    const low = Math.fround(tLow), high = Math.fround(tHigh);
    for (let i = 0; i < samples; ++i) {
      t[i] = samples > 1 ? Math.fround(low + Math.fround(Math.fround(high - low) *
                           Math.fround(i / (samples - 1)))) : high;
    }
    return { t, values };
  }

  function measureShader(state, entry) {
    // The shader's largest relative error on the epicenter t^n >= 0.6, against t^n in
    // float64 at the very float32 t the shader saw.
    const n = state.n;
    const tLow = Math.pow(DATA.epicenter, 1 / n);
    const { t, values } = sampleLobe(entry, n, tLow, 1.0, DATA.plot_samples);
    let worst = 0, at = 1;
    const errors = new Float64Array(t.length);
    for (let i = 0; i < t.length; ++i) {
      const exact = Math.pow(t[i], n);
      errors[i] = exact >= DATA.epicenter ? values[i] / exact - 1 : NaN;
      if (Math.abs(errors[i]) > Math.abs(worst)) { worst = errors[i]; at = t[i]; }
    }
    return { max_rel_error: Math.abs(worst), signed_error: worst, argmax_t: at, t, errors };
  }

  // ---------------------------------------------------------------- the plot

  function drawPlot(state, entry, measured) {
    const plot = $("plot");
    const context = plot.getContext("2d");
    const width = plot.width, height = plot.height;
    context.fillStyle = "#fff";
    context.fillRect(0, 0, width, height);
    const n = state.n;
    const tLow = Math.max(Math.pow(1e-3, 1 / n), 0);
    const { t, values } = sampleLobe(entry, n, tLow, 1.0, DATA.plot_samples);
    const left = 60, right = width - 20;
    const panels = [[20, 300], [340, 490]];
    const x = (value, low) => left + (value - low) / (1 - low) * (right - left);
    context.font = "12px system-ui, sans-serif";

    // The lobe against t, with the epicenter shaded.
    const [top, bottom] = panels[0];
    const y = (value) => bottom - value / 1.05 * (bottom - top);
    const epicenterLow = Math.pow(DATA.epicenter, 1 / n);
    context.fillStyle = "#eef4ff";
    context.fillRect(x(epicenterLow, tLow), top, right - x(epicenterLow, tLow), bottom - top);
    axes(context, left, right, top, bottom, `t from ${tLow.toPrecision(4)} to 1`, "lobe");
    curve(context, t.length, (i) => x(t[i], tLow), (i) => y(Math.pow(t[i], n)), "#888", 3);
    curve(context, t.length, (i) => x(t[i], tLow), (i) => y(values[i]), "#c0392b", 1.5);
    context.fillStyle = "#888";
    context.fillText("exact t^n", right - 200, top + 16);
    context.fillStyle = "#c0392b";
    context.fillText(`${state.method} (the shader, on the GPU)`, right - 200, top + 32);
    context.fillStyle = "#555";
    context.textAlign = "right";
    context.fillText("epicenter 0.6 \u2264 t^n \u2264 1 \u2192", x(epicenterLow, tLow) - 4,
                     bottom - 6);
    context.textAlign = "left";
    for (const tick of [0, 0.5, 1]) {
      context.fillText(String(tick), left - 22, y(tick) + 4);
    }

    // The relative error on the epicenter.
    const [top2, bottom2] = panels[1];
    const span = Math.max(measured.max_rel_error * 1.1, 1e-7);
    const y2 = (value) => top2 + (span - value) / (2 * span) * (bottom2 - top2);
    axes(context, left, right, top2, bottom2, "t on the epicenter", "rel. error");
    context.strokeStyle = "#bbb";
    context.beginPath();
    context.moveTo(left, y2(0));
    context.lineTo(right, y2(0));
    context.stroke();
    const errors = measured.errors;
    curve(context, errors.length, (i) => x(measured.t[i], epicenterLow),
          (i) => y2(errors[i]), "#c0392b", 1.5);
    context.fillStyle = "#222";
    context.fillText(`\u00b1${percent(span)}`, 4, top2 + 12);
    context.fillText(`max |f/t^n - 1| = ${percent(measured.max_rel_error)} at t = ` +
                     measured.argmax_t.toFixed(6), left + 8, top2 + 16);
  }

  function axes(context, left, right, top, bottom, xLabel, yLabel) {
    context.strokeStyle = "#222";
    context.lineWidth = 1;
    context.strokeRect(left, top, right - left, bottom - top);
    context.fillStyle = "#222";
    context.fillText(xLabel, left, bottom + 16);
    context.fillText(yLabel, 4, (top + bottom) / 2);
  }

  function curve(context, count, x, y, color, width) {
    context.strokeStyle = color;
    context.lineWidth = width;
    context.beginPath();
    let started = false;
    for (let i = 0; i < count; ++i) {
      const py = y(i);
      if (!Number.isFinite(py)) { started = false; continue; }
      if (started) context.lineTo(x(i), py);
      else { context.moveTo(x(i), py); started = true; }
    }
    context.stroke();
  }

  function percent(value) {
    return value === 0 ? "0 %" : (100 * value).toPrecision(3) + " %";
  }

  // ---------------------------------------------------------------- readouts

  function nearestRecord(records, n) {
    let best = records[0];
    for (const record of records) {
      if (Math.abs(Math.log(record.n / n)) < Math.abs(Math.log(best.n / n))) best = record;
    }
    return best;
  }

  function cell(text, number) {
    const td = document.createElement("td");
    td.textContent = text;
    if (number) td.className = "number";
    return td;
  }

  function row(table, name, value, number) {
    const tr = document.createElement("tr");
    const th = document.createElement("th");
    th.textContent = name;
    tr.appendChild(th);
    tr.appendChild(cell(value, number));
    table.appendChild(tr);
  }

  function format(value) {
    if (typeof value === "number") {
      return Number.isInteger(value) ? String(value) : value.toPrecision(6);
    }
    if (Array.isArray(value)) return "[" + value.map(format).join(", ") + "]";
    return String(value);
  }

  function showReadouts(state, measured) {
    const method = DATA.methods[state.method];
    const record = nearestRecord(variantOf(state).records, state.n);
    const aside = $("readouts");
    aside.textContent = "";
    const heading = document.createElement("h2");
    heading.textContent = state.method;
    aside.appendChild(heading);
    const formula = document.createElement("p");
    formula.innerHTML = "<code></code><br><small></small>";
    formula.querySelector("code").textContent = method.formula;
    formula.querySelector("small").textContent = method.reference;
    aside.appendChild(formula);

    const shader = document.createElement("table");
    shader.id = "shader-readout";
    row(shader, "n", format(state.n), true);
    if (method.option) row(shader, method.option, String(state.option), true);
    row(shader, "shader's max rel. error on the epicenter", percent(measured.max_rel_error),
        true);
    row(shader, "at t", measured.argmax_t.toFixed(6), true);
    const caption = document.createElement("p");
    caption.textContent = `Measured here: the exported shader evaluated on this GPU at ` +
      `${DATA.plot_samples} values of t on the epicenter, against t^n in float64.`;
    aside.appendChild(caption);
    aside.appendChild(shader);

    const library = document.createElement("table");
    library.id = "library-readout";
    row(library, "n", format(record.n), true);
    for (const [key, value] of Object.entries(record.params)) {
      if (key === "coefficients" || key === "interval") continue;
      row(library, key, format(value), true);
    }
    row(library, "max rel. error on the epicenter", percent(record.max_rel_error), true);
    row(library, "max abs. error on [0, 1]", format(record.max_abs_error), true);
    row(library, "monotone", record.monotonic ? "yes" : "no");
    for (const key of ["multiplications", "divisions", "additions", "transcendentals",
                       "comparisons", "conversions", "lookups"]) {
      row(library, key, String(record[key]), true);
    }
    const libraryCaption = document.createElement("p");
    libraryCaption.textContent = `The library's measurement (specshade.analysis.metrics.measure` +
      `) at n = ${record.n}, the nearest of the exponents measured when this page was ` +
      `written (${DATA.n_grid.join(", ")}); constants fitted for that n, operation counts ` +
      "per pixel.";
    aside.appendChild(libraryCaption);
    aside.appendChild(library);
    return record;
  }

  // ---------------------------------------------------------------- controls

  function fillSelect(select, values, selected) {
    select.textContent = "";
    for (const value of values) {
      const option = document.createElement("option");
      option.value = String(value);
      option.textContent = String(value);
      option.selected = String(value) === String(selected);
      select.appendChild(option);
    }
  }


  function syncControls(state) {
    const method = DATA.methods[state.method];
    fillSelect($("scene"), DATA.scene_names, state.scene);
    fillSelect($("method"), DATA.method_names, state.method);
    $("option-label").hidden = !method.option;
    if (method.option) {
      $("option-label").firstChild.textContent = method.option + " ";
      fillSelect($("option"), method.option_values, state.option);
    }
    const [low, high] = method.n_range;
    $("n").min = low;
    $("n").max = high;
    $("n").value = state.n;
    $("n-range").max = Math.log2(high);
    $("n-range").value = Math.log2(state.n);
    $("view").value = state.view;
    $("scale").value = String(state.scale);
    $("scale-label").hidden = state.view !== "error";
  }

  function readControls() {
    const state = Object.assign({}, current);
    state.scene = $("scene").value;
    const method = $("method").value;
    if (method !== state.method) {
      state.method = method;
      state.option = DATA.methods[method].default_option;
    } else if (DATA.methods[method].option) {
      state.option = Number($("option").value);
    }
    const [low, high] = DATA.methods[state.method].n_range;
    const n = Number($("n").value);
    state.n = Number.isFinite(n) ? Math.min(Math.max(n, low), high) : current.n;
    state.view = $("view").value;
    state.scale = Number($("scale").value);
    return state;
  }

  // ---------------------------------------------------------------- drawing it all

  let current = null;
  const explorer = { ready: false, state: null, measured: null, record: null };
  window.specshadeExplorer = explorer;

  function render(state, updateUrl) {
    current = state;
    syncControls(state);
    const entry = programsFor(state);
    const measured = measureShader(state, entry);
    const plot = state.scene === "plot";
    canvas.hidden = plot;
    $("plot").hidden = !plot;
    $("labels").hidden = plot;
    if (plot) drawPlot(state, entry, measured);
    else drawFrame(state, entry);
    if (orbit.scene !== state.scene) orbit.eye = null;
    $("reset-view").hidden = plot || !orbit.eye;
    $("view-note").textContent = plot ? "" : (orbit.eye
      ? "Orbited view: drag to turn the camera; the lights stay in place."
      : "The software renderer's camera, lights and materials (Phong shading, Blinn lobe); " +
        "drag to turn the camera.") + (state.scene === "spheres"
      ? " The spheres carry their own exponents n = 1, 4, 16, 64, 256; the n control sets " +
        "the readouts and the plot." : "");
    $("legend").innerHTML = state.view === "error" && !plot
      ? `|approximation - exact| in sRGB: 0 <span class="bar"></span> ${state.scale}/255`
      : "";
    explorer.record = showReadouts(state, measured);
    $("shader-code").textContent = entry.code;
    explorer.state = Object.assign({}, state);
    explorer.measured = { max_rel_error: measured.max_rel_error, argmax_t: measured.argmax_t };
    if (updateUrl) {
      try {
        history.replaceState(null, "", stateSearch(state));
      } catch (error) {
        // Some browsers refuse to rewrite file:// URLs; the state still shows on the page.
      }
    }
  }

  explorer.readPixels = function () {
    // The frame as RGBA8, top row first, base64 (what the tests compare).
    const width = canvas.width, height = canvas.height;
    const bytes = new Uint8Array(width * height * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, bytes);
    const flipped = new Uint8Array(bytes.length);
    const stride = width * 4;
    for (let y = 0; y < height; ++y) {
      flipped.set(bytes.subarray((height - 1 - y) * stride, (height - y) * stride), y * stride);
    }
    let text = "";
    for (let i = 0; i < flipped.length; i += 32768) {
      text += String.fromCharCode.apply(null, flipped.subarray(i, i + 32768));
    }
    return { width, height, base64: btoa(text) };
  };

  explorer.show = function (search) {
    messages.length = 0;
    const state = parseState(search);
    showMessages();
    render(state, true);
    return explorer.state;
  };

  function start() {
    if (!gl) {
      messages.push("this browser gives no WebGL 2 context: the explorer needs WebGL 2");
      showMessages();
      return;
    }
    const state = parseState(window.location.search);
    showMessages();
    for (const id of ["scene", "method", "option", "n", "view", "scale"]) {
      $(id).addEventListener("change", () => render(readControls(), true));
    }
    $("n-range").addEventListener("input", () => {
      $("n").value = Number(Math.pow(2, Number($("n-range").value)).toPrecision(4));
      render(readControls(), true);
    });
    startOrbit();
    render(state, false);
    explorer.ready = true;
    document.body.dataset.ready = "true";
  }

  start();
})();
