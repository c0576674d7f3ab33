// A small WebGL2 renderer for one triangle mesh: per-vertex colour from a scalar field,
// two-sided Lambert shading, an orbit camera, pinned vertices as points, and the picking
// helpers the page's mouse drag needs (project a vertex, cast a ray through a pixel).
//
// Hand-written rather than three.js: the page draws one mesh with one shader, needs no scene
// graph, loaders or bundler, and the picking works on the simulation's own position array;
// about 300 lines against a 600 kB dependency copied into dist/.

const VERT = `#version 300 es
in vec3 aPos;
in vec3 aNormal;
in float aValue;
uniform mat4 uViewProj;
out vec3 vNormal;
out float vValue;
out vec3 vWorld;
void main() {
  vNormal = aNormal;
  vValue = aValue;
  vWorld = aPos;
  gl_Position = uViewProj * vec4(aPos, 1.0);
}`;

// Colour map: a five-stop approximation of viridis; NaN (a value the geometry could not give)
// is drawn grey.
const FRAG = `#version 300 es
precision highp float;
in vec3 vNormal;
in float vValue;
in vec3 vWorld;
uniform vec3 uEye;
uniform vec3 uLight;
out vec4 outColor;
vec3 viridis(float t) {
  const vec3 c0 = vec3(0.267, 0.005, 0.329);
  const vec3 c1 = vec3(0.229, 0.322, 0.546);
  const vec3 c2 = vec3(0.128, 0.567, 0.551);
  const vec3 c3 = vec3(0.369, 0.789, 0.383);
  const vec3 c4 = vec3(0.993, 0.906, 0.144);
  t = clamp(t, 0.0, 1.0) * 4.0;
  if (t < 1.0) return mix(c0, c1, t);
  if (t < 2.0) return mix(c1, c2, t - 1.0);
  if (t < 3.0) return mix(c2, c3, t - 2.0);
  return mix(c3, c4, t - 3.0);
}
void main() {
  vec3 n = normalize(vNormal);
  vec3 toEye = normalize(uEye - vWorld);
  if (dot(n, toEye) < 0.0) n = -n;
  float diffuse = max(dot(n, normalize(uLight)), 0.0);
  vec3 base = isnan(vValue) ? vec3(0.55) : viridis(vValue);
  outColor = vec4(base * (0.35 + 0.65 * diffuse), 1.0);
}`;

const POINT_VERT = `#version 300 es
in vec3 aPos;
uniform mat4 uViewProj;
uniform float uSize;
void main() {
  gl_Position = uViewProj * vec4(aPos, 1.0);
  gl_PointSize = uSize;
}`;

const POINT_FRAG = `#version 300 es
precision highp float;
uniform vec3 uColor;
out vec4 outColor;
void main() { outColor = vec4(uColor, 1.0); }`;

function compile(gl, vs, fs) {
  const prog = gl.createProgram();
  for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
      throw new Error(`shader compile failed: ${gl.getShaderInfoLog(s)}`);
    }
    gl.attachShader(prog, s);
  }
  gl.linkProgram(prog);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
    throw new Error(`shader link failed: ${gl.getProgramInfoLog(prog)}`);
  }
  return prog;
}

// 4x4 matrices, column-major Float32Array (WebGL's layout).
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2);
  const m = new Float32Array(16);
  m[0] = f / aspect;
  m[5] = f;
  m[10] = (far + near) / (near - far);
  m[11] = -1;
  m[14] = (2 * far * near) / (near - far);
  return m;
}

function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
function cross(a, b) {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}
function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
function normalize(a) {
  const l = Math.hypot(a[0], a[1], a[2]) || 1;
  return [a[0] / l, a[1] / l, a[2] / l];
}

function lookAt(eye, target, up) {
  const f = normalize(sub(target, eye));
  const s = normalize(cross(f, up));
  const u = cross(s, f);
  const m = new Float32Array(16);
  m[0] = s[0]; m[4] = s[1]; m[8] = s[2];
  m[1] = u[0]; m[5] = u[1]; m[9] = u[2];
  m[2] = -f[0]; m[6] = -f[1]; m[10] = -f[2];
  m[12] = -dot(s, eye); m[13] = -dot(u, eye); m[14] = dot(f, eye);
  m[15] = 1;
  return m;
}

function mul(a, b) {
  const m = new Float32Array(16);
  for (let c = 0; c < 4; c++) {
    for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      m[c * 4 + r] = s;
    }
  }
  return m;
}

// The camera orbits `target` at `distance` (m), azimuth `yaw` about +z, elevation `pitch`
// (radians); z is up.
export class OrbitCamera {
  constructor() {
    this.target = [0.5, 0.5, 0];
    this.distance = 2.2;
    this.yaw = -Math.PI / 2;
    this.pitch = 0.6;
    this.fovy = Math.PI / 4;
  }
  eye() {
    const c = Math.cos(this.pitch);
    return [
      this.target[0] + this.distance * c * Math.cos(this.yaw),
      this.target[1] + this.distance * c * Math.sin(this.yaw),
      this.target[2] + this.distance * Math.sin(this.pitch),
    ];
  }
  // Frames the points `pos` (flat xyz array): target at their box centre, distance to fit.
  fit(pos) {
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < pos.length; i += 3) {
      for (let k = 0; k < 3; k++) {
        lo[k] = Math.min(lo[k], pos[i + k]);
        hi[k] = Math.max(hi[k], pos[i + k]);
      }
    }
    this.target = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
    const r = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2;
    this.distance = Math.max(1.6 * r / Math.tan(this.fovy / 2), 0.5);
  }
  orbit(dx, dy) {
    this.yaw -= dx * 0.008;
    this.pitch = Math.min(1.5, Math.max(-1.5, this.pitch + dy * 0.008));
  }
  zoom(factor) {
    this.distance = Math.min(50, Math.max(0.1, this.distance * factor));
  }
  viewProj(aspect) {
    const view = lookAt(this.eye(), this.target, [0, 0, 1]);
    return mul(perspective(this.fovy, aspect, 0.01, 100), view);
  }
}

export class Renderer {
  constructor(canvas) {
    this.canvas = canvas;
    const gl = canvas.getContext('webgl2', { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error('WebGL2 is not available in this browser');
    this.gl = gl;
    this.mesh = compile(gl, VERT, FRAG);
    this.points = compile(gl, POINT_VERT, POINT_FRAG);
    this.vao = gl.createVertexArray();
    this.buf = { pos: gl.createBuffer(), normal: gl.createBuffer(), value: gl.createBuffer() };
    this.index = gl.createBuffer();
    this.pinVao = gl.createVertexArray();
    this.pinBuf = gl.createBuffer();
    this.grabVao = gl.createVertexArray();
    this.grabBuf = gl.createBuffer();
    this.camera = new OrbitCamera();
    this.count = 0;
  }

  // A new mesh: triangles `faces` (flat Uint32Array) over `n` vertices.
  setMesh(faces, n) {
    const gl = this.gl;
    this.faces = faces;
    this.n = n;
    this.normals = new Float32Array(3 * n);
    this.count = faces.length;
    gl.bindVertexArray(this.vao);
    const attr = (name, buf, size) => {
      const loc = gl.getAttribLocation(this.mesh, name);
      gl.bindBuffer(gl.ARRAY_BUFFER, buf);
      gl.bufferData(gl.ARRAY_BUFFER, 4 * size * n, gl.DYNAMIC_DRAW);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
    };
    attr('aPos', this.buf.pos, 3);
    attr('aNormal', this.buf.normal, 3);
    attr('aValue', this.buf.value, 1);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.index);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, faces, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
  }

  // Area-weighted vertex normals of positions `p` (Float32Array, xyz).
  computeNormals(p) {
    const nrm = this.normals;
    nrm.fill(0);
    const f = this.faces;
    for (let t = 0; t < f.length; t += 3) {
      const a = 3 * f[t], b = 3 * f[t + 1], c = 3 * f[t + 2];
      const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
      const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      for (const k of [a, b, c]) {
        nrm[k] += nx; nrm[k + 1] += ny; nrm[k + 2] += nz;
      }
    }
    return nrm;
  }

  // Draws positions `p` (Float32Array xyz), colour values `v` (Float32Array in [0, 1] or
  // NaN), pinned-vertex positions `pins` and the grabbed-vertex positions `grab` (both xyz).
  draw(p, v, pins, grab) {
    const gl = this.gl;
    const canvas = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.round(canvas.clientWidth * dpr), h = Math.round(canvas.clientHeight * dpr);
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    gl.viewport(0, 0, w, h);
    gl.clearColor(0.93, 0.94, 0.96, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    const vp = this.camera.viewProj(w / h);
    this.lastViewProj = vp;
    gl.useProgram(this.mesh);
    gl.uniformMatrix4fv(gl.getUniformLocation(this.mesh, 'uViewProj'), false, vp);
    gl.uniform3fv(gl.getUniformLocation(this.mesh, 'uEye'), this.camera.eye());
    gl.uniform3fv(gl.getUniformLocation(this.mesh, 'uLight'), [0.3, -0.5, 0.8]);
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buf.pos);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, p);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buf.normal);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, this.computeNormals(p));
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buf.value);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, v);
    gl.drawElements(gl.TRIANGLES, this.count, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
    this.drawPoints(this.pinVao, this.pinBuf, pins, 5 * dpr, [0.85, 0.15, 0.15], vp);
    this.drawPoints(this.grabVao, this.grabBuf, grab, 9 * dpr, [1.0, 0.5, 0.0], vp);
  }

  drawPoints(vao, buf, pts, size, color, vp) {
    if (!pts || pts.length === 0) return;
    const gl = this.gl;
    gl.useProgram(this.points);
    gl.uniformMatrix4fv(gl.getUniformLocation(this.points, 'uViewProj'), false, vp);
    gl.uniform1f(gl.getUniformLocation(this.points, 'uSize'), size);
    gl.uniform3fv(gl.getUniformLocation(this.points, 'uColor'), color);
    gl.bindVertexArray(vao);
    const loc = gl.getAttribLocation(this.points, 'aPos');
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.bufferData(gl.ARRAY_BUFFER, pts, gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 0, 0);
    gl.disable(gl.DEPTH_TEST);
    gl.drawArrays(gl.POINTS, 0, pts.length / 3);
    gl.enable(gl.DEPTH_TEST);
    gl.bindVertexArray(null);
  }

  // Canvas CSS pixel (x, y) and depth in [-1, 1] of world point q, or null behind the eye.
  project(q) {
    const m = this.camera.viewProj(this.canvas.clientWidth / this.canvas.clientHeight);
    const x = m[0] * q[0] + m[4] * q[1] + m[8] * q[2] + m[12];
    const y = m[1] * q[0] + m[5] * q[1] + m[9] * q[2] + m[13];
    const z = m[2] * q[0] + m[6] * q[1] + m[10] * q[2] + m[14];
    const w = m[3] * q[0] + m[7] * q[1] + m[11] * q[2] + m[15];
    if (w <= 0) return null;
    return {
      x: (x / w * 0.5 + 0.5) * this.canvas.clientWidth,
      y: (0.5 - y / w * 0.5) * this.canvas.clientHeight,
      depth: z / w,
    };
  }

  // The ray through canvas CSS pixel (x, y): origin (the eye) and unit direction.
  ray(x, y) {
    const cam = this.camera;
    const eye = cam.eye();
    const f = normalize(sub(cam.target, eye));
    const s = normalize(cross(f, [0, 0, 1]));
    const u = cross(s, f);
    const aspect = this.canvas.clientWidth / this.canvas.clientHeight;
    const t = Math.tan(cam.fovy / 2);
    const nx = (x / this.canvas.clientWidth * 2 - 1) * t * aspect;
    const ny = (1 - y / this.canvas.clientHeight * 2) * t;
    const d = normalize([0, 1, 2].map((k) => f[k] + nx * s[k] + ny * u[k]));
    return { origin: eye, dir: d, forward: f };
  }
}

export { dot, sub, normalize };
