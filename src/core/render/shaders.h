// GLSL 4.30 sources of the compositor, embedded as raw strings (private to the render stage).
// Conventions: pixel (i, j) of the image is texel (i, j) of every 2D texture and fragment
// (i + 0.5, j + 0.5) of the framebuffer (row 0 = first image row, no flips anywhere); pixel
// centres are at integer coordinates as in StereoCamera::project. Camera frame: x right,
// y down, z forward; all lengths in metres.
#pragma once

namespace fiv {
namespace render {
namespace shaders {

// Full-screen triangle.
constexpr const char* kVertex = R"GLSL(#version 430 core
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)GLSL";

// Declarations and helpers shared by the liquid and smoke fragment shaders.
constexpr const char* kCommon = R"GLSL(#version 430 core
uniform sampler2D uFrame;    // RGBA8, bilinear
uniform sampler2D uDepth;    // R32F scene depth (m), 1e30 where nothing is known
uniform sampler3D uGrid;     // R32F fluid grid, trilinear, border = the grid's background value
uniform vec4 uIntr;          // fx fy cx cy (pixels)
uniform vec2 uSize;          // width height (pixels)
uniform mat3 uC2G;           // camera -> grid rotation
uniform vec3 uC2Gt;          // camera -> grid translation
uniform mat3 uG2C;           // grid -> camera rotation
uniform vec3 uOrigin;        // centre of voxel (0,0,0), grid frame
uniform float uVoxel;        // voxel edge (m)
uniform vec3 uDims;          // nx ny nz
uniform vec3 uBoxMin;        // grid frame: outside [uBoxMin, uBoxMax] the field is the background
uniform vec3 uBoxMax;
uniform float uNear;         // m
uniform vec3 uLightDir;      // camera frame, unit, towards the light
uniform vec3 uLightRGB;
out vec4 fragColor;

vec2 project(vec3 p) { return vec2(uIntr.x * p.x / p.z + uIntr.z, uIntr.y * p.y / p.z + uIntr.w); }
bool onScreen(vec2 uv) { return all(greaterThanEqual(uv, vec2(-0.5))) && all(lessThan(uv, uSize - vec2(0.5))); }
vec3 frameColour(vec2 uv) { return textureLod(uFrame, (uv + vec2(0.5)) / uSize, 0.0).rgb; }
float sceneDepth(vec2 uv) {
  ivec2 ij = clamp(ivec2(floor(uv + vec2(0.5))), ivec2(0), ivec2(uSize) - ivec2(1));
  return texelFetch(uDepth, ij, 0).r;
}
vec3 gridTexcoord(vec3 pc) { return ((uC2G * pc + uC2Gt - uOrigin) / uVoxel + vec3(0.5)) / uDims; }
float field(vec3 pc) { return textureLod(uGrid, gridTexcoord(pc), 0.0).r; }
// Parameter interval of the camera ray o + t d (camera frame) inside the grid's box.
vec2 boxInterval(vec3 oc, vec3 dc) {
  vec3 o = uC2G * oc + uC2Gt;
  vec3 d = uC2G * dc;
  d = vec3(abs(d.x) < 1e-12 ? 1e-12 : d.x, abs(d.y) < 1e-12 ? 1e-12 : d.y, abs(d.z) < 1e-12 ? 1e-12 : d.z);
  vec3 t0 = (uBoxMin - o) / d, t1 = (uBoxMax - o) / d;
  vec3 lo = min(t0, t1), hi = max(t0, t1);
  return vec2(max(max(lo.x, lo.y), lo.z), min(min(hi.x, hi.y), hi.z));
}
// Primary ray of this fragment's pixel (unit direction) and where it meets the scene.
vec3 primaryRay(out ivec2 ij, out float tScene) {
  ij = ivec2(gl_FragCoord.xy);
  vec3 d = normalize(vec3((float(ij.x) - uIntr.z) / uIntr.x, (float(ij.y) - uIntr.w) / uIntr.y, 1.0));
  tScene = texelFetch(uDepth, ij, 0).r / d.z;
  return d;
}
)GLSL";

constexpr const char* kLiquid = R"GLSL(
uniform float uIor;
uniform vec3 uAbsorption;    // 1/m
uniform float uReflScale;
uniform float uSpecular;
uniform float uShininess;
uniform int uMaxTrace;
uniform float uMinStep;      // m
uniform float uEps;          // m, offset of secondary ray origins from the surface
uniform int uMaxBounces;
uniform float uMarchStep;    // m, longest step along secondary rays
uniform float uMarchPx;      // px, screen-space advance per step
uniform int uMaxMarch;
uniform int uBisect;
uniform int uBias;
uniform float uDiscThr;      // m
uniform float uFarOffset;    // px

// Outward unit normal of the level set at pc (camera frame); zero where the gradient vanishes.
vec3 surfaceNormal(vec3 pc) {
  vec3 tc = gridTexcoord(pc);
  vec3 h = vec3(1.0) / uDims;
  vec3 g = vec3(textureLod(uGrid, tc + vec3(h.x, 0, 0), 0.0).r - textureLod(uGrid, tc - vec3(h.x, 0, 0), 0.0).r,
                textureLod(uGrid, tc + vec3(0, h.y, 0), 0.0).r - textureLod(uGrid, tc - vec3(0, h.y, 0), 0.0).r,
                textureLod(uGrid, tc + vec3(0, 0, h.z), 0.0).r - textureLod(uGrid, tc - vec3(0, 0, h.z), 0.0).r);
  float l = length(g);
  return l > 1e-20 ? uG2C * (g / l) : vec3(0.0);
}

// Step along o + t d at p that moves the projection by about uMarchPx pixels (depth-map
// resolution), within [1 mm, uMarchStep].
float sceneStep(vec3 p, vec3 d) {
  float z = max(p.z, uNear);
  vec2 rate = uIntr.xy * abs(d.xy * z - p.xy * d.z) / (z * z);
  return clamp(uMarchPx / max(max(rate.x, rate.y), 1e-6), 0.001, uMarchStep);
}

// The ray o + t d is in front of the scene at lo and behind it at hi: bisection, then the
// video colour at the hit, or at the far side when the hit is a depth discontinuity.
vec3 resolveHit(vec3 o, vec3 d, float lo, float hi) {
  for (int k = 0; k < uBisect; ++k) {
    float m = 0.5 * (lo + hi);
    vec3 p = o + m * d;
    if (p.z >= sceneDepth(project(p))) hi = m; else lo = m;
  }
  vec3 pl = o + lo * d, ph = o + hi * d;
  vec2 ul = project(pl), uh = project(ph);
  float zl = sceneDepth(ul), zh = sceneDepth(uh);
  if (uBias != 0 && (ph.z - zh) > uDiscThr && (zl - zh) > uDiscThr) {
    // The ray passes behind a nearer surface's edge: not a surface hit. Bias to the far side.
    vec2 s = uh - ul;
    float ls = length(s);
    s = ls > 1e-9 ? s / ls : vec2(0.0);
    return frameColour(ul - s * uFarOffset);
  }
  return frameColour(uh);
}

// Colour seen along o + t d (camera frame, in air): march against the scene depth map.
vec3 traceScene(vec3 o, vec3 d) {
  float tPrev = 0.0;
  vec2 last = o.z > uNear ? project(o) : uSize * 0.5;
  for (int i = 1; i <= uMaxMarch; ++i) {
    float t = tPrev + sceneStep(o + tPrev * d, d);
    vec3 p = o + t * d;
    if (p.z <= uNear) break;
    vec2 uv = project(p);
    if (!onScreen(uv)) break;
    if (p.z >= sceneDepth(uv)) return resolveHit(o, d, tPrev, t);
    last = uv;
    tPrev = t;
  }
  // Left the view (or ran out of steps): the colour where it was last seen.
  return frameColour(clamp(last, vec2(0.0), uSize - vec2(1.0)));
}

// Colour seen along o + t d from just inside the liquid: the ray meets the scene inside the
// liquid, or leaves it (Snell out into the air, or total internal reflection). pathLen: length
// travelled inside the liquid (for the absorption).
vec3 traceLiquid(vec3 o, vec3 d, out float pathLen) {
  pathLen = 0.0;
  int bounces = 0;
  float t = 0.0;
  float phi = field(o);
  for (int i = 0; i < uMaxTrace; ++i) {
    float tn = t + min(max(-phi * 0.9, uMinStep), sceneStep(o + t * d, d));
    vec3 pn = o + tn * d;
    if (pn.z <= uNear) break;
    vec2 uv = project(pn);
    if (!onScreen(uv)) break;
    bool behind = pn.z >= sceneDepth(uv);
    float phin = field(pn);
    if (phin <= 0.0) {
      if (behind) {  // meets the scene inside the liquid
        pathLen += tn;
        return resolveHit(o, d, t, tn);
      }
      t = tn;
      phi = phin;
      continue;
    }
    // Leaves the liquid in (t, tn]: find the surface.
    float lo = t, hi = tn;
    for (int k = 0; k < uBisect + 4; ++k) {
      float m = 0.5 * (lo + hi);
      if (field(o + m * d) > 0.0) hi = m; else lo = m;
    }
    vec3 pe = o + lo * d;
    if (behind && pe.z >= sceneDepth(project(pe))) {  // the scene comes first
      pathLen += lo;
      return resolveHit(o, d, t, lo);
    }
    pathLen += lo;
    vec3 n = surfaceNormal(pe);
    if (dot(n, n) < 0.5) n = d;
    if (dot(n, d) < 0.0) n = -n;
    vec3 dout = refract(d, -n, uIor);
    if (dot(dout, dout) > 0.0 || bounces >= uMaxBounces)
      return traceScene(pe + n * (2.0 * uEps), dot(dout, dout) > 0.0 ? dout : d);
    // Total internal reflection: continue inside.
    ++bounces;
    o = pe - n * uEps;
    d = reflect(d, -n);
    t = 0.0;
    phi = field(o);
  }
  return traceScene(o + t * d, d);
}

void main() {
  ivec2 ij;
  float tScene;
  vec3 d = primaryRay(ij, tScene);
  vec3 src = texelFetch(uFrame, ij, 0).rgb;
  vec2 box = boxInterval(vec3(0.0), d);
  float t0 = max(box.x, uNear / d.z), t1 = min(box.y, tScene);
  fragColor = vec4(src, 1.0);
  if (!(t0 < t1)) return;
  // Sphere tracing to the first zero crossing before the scene.
  float t = t0;
  float phi = field(t * d);
  bool inside = phi <= 0.0;  // the camera is in the liquid (or the grid's background is liquid)
  bool hit = false;
  if (!inside) {
    for (int i = 0; i < uMaxTrace && t < t1; ++i) {
      float tn = min(t + max(phi * 0.9, uMinStep), t1);
      float pn = field(tn * d);
      if (pn <= 0.0) {
        float lo = t, hi = tn;
        for (int k = 0; k < uBisect + 4; ++k) {
          float m = 0.5 * (lo + hi);
          if (field(m * d) <= 0.0) hi = m; else lo = m;
        }
        t = hi;
        hit = true;
        break;
      }
      t = tn;
      phi = pn;
    }
    if (!hit) return;
  }
  vec3 p = t * d;
  float pathLen;
  if (inside) {
    vec3 c = traceLiquid(p, d, pathLen);
    fragColor = vec4(c * exp(-uAbsorption * pathLen), 1.0);
    return;
  }
  vec3 n = surfaceNormal(p);
  if (dot(n, n) < 0.5) n = -d;
  if (dot(n, d) > 0.0) n = -n;
  // Exact unpolarised Fresnel reflectance, air (1) -> liquid (uIor).
  float cosi = clamp(-dot(d, n), 0.0, 1.0);
  float eta = 1.0 / uIor;
  float sint2 = eta * eta * (1.0 - cosi * cosi);
  float F = 1.0;
  if (sint2 < 1.0) {
    float cost = sqrt(1.0 - sint2);
    float rs = (cosi - uIor * cost) / (cosi + uIor * cost);
    float rp = (uIor * cosi - cost) / (uIor * cosi + cost);
    F = 0.5 * (rs * rs + rp * rp);
  }
  F = clamp(F * uReflScale, 0.0, 1.0);
  vec3 r = reflect(d, n);
  vec3 colour = vec3(0.0);
  if (F > 0.0) colour += F * traceScene(p + n * (2.0 * uEps), r);
  if (F < 1.0) {
    vec3 dt = refract(d, n, eta);
    vec3 c = traceLiquid(p - n * uEps, dt, pathLen);
    colour += (1.0 - F) * c * exp(-uAbsorption * pathLen);
  }
  if (uSpecular > 0.0) colour += uSpecular * uLightRGB * pow(max(dot(r, uLightDir), 0.0), uShininess);
  fragColor = vec4(colour, 1.0);
}
)GLSL";

constexpr const char* kSmoke = R"GLSL(
uniform sampler3D uLight;    // R32F light transmittance per light cell, clamped to the edge
uniform float uExt;          // extinction per unit density
uniform float uAlbedo;
uniform float uAmbient;
uniform float uStep;         // m
uniform vec3 uSmokeRGB;

void main() {
  ivec2 ij;
  float tScene;
  vec3 d = primaryRay(ij, tScene);
  vec3 src = texelFetch(uFrame, ij, 0).rgb;
  vec2 box = boxInterval(vec3(0.0), d);
  float t0 = max(box.x, uNear / d.z), t1 = min(box.y, tScene);
  fragColor = vec4(src, 1.0);
  if (!(t0 < t1)) return;
  int n = clamp(int(ceil((t1 - t0) / uStep)), 1, 8192);
  float dt = (t1 - t0) / float(n);
  float T = 1.0;
  vec3 L = vec3(0.0);
  for (int i = 0; i < n; ++i) {
    vec3 tc = gridTexcoord((t0 + (float(i) + 0.5) * dt) * d);
    float sigma = max(textureLod(uGrid, tc, 0.0).r, 0.0) * uExt;
    if (sigma > 0.0) {
      float a = exp(-sigma * dt);
      float Tl = textureLod(uLight, tc, 0.0).r;
      L += T * (1.0 - a) * uAlbedo * uSmokeRGB * (uLightRGB * Tl + vec3(uAmbient));
      T *= a;
      if (T < 1e-4) break;
    }
  }
  fragColor = vec4(src * T + L, 1.0);
}
)GLSL";

// Light transmittance towards a directional light at the centres of a light volume of at most
// smoke_light_resolution^3 cells spanning the grid (one thread a cell).
constexpr const char* kLightCompute = R"GLSL(#version 430 core
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
layout(r32f, binding = 0) writeonly uniform image3D uOut;
uniform sampler3D uGrid;
uniform vec3 uDims;     // grid voxels per axis
uniform vec3 uLDims;    // light cells per axis
uniform vec3 uDirVox;   // unit direction towards the light, voxel index space
uniform float uStepVox; // march step, voxels
uniform float uExt;     // extinction per unit density
uniform float uVoxel;   // m
uniform int uMaxSteps;
void main() {
  ivec3 id = ivec3(gl_GlobalInvocationID);
  if (any(greaterThanEqual(id, ivec3(uLDims)))) return;
  vec3 q0 = (vec3(id) + vec3(0.5)) * (uDims / uLDims) - vec3(0.5);  // grid voxel coordinates
  float tau = 0.0;
  for (int k = 0; k < uMaxSteps; ++k) {
    vec3 q = q0 + (float(k) + 0.5) * uStepVox * uDirVox;
    if (any(lessThan(q, vec3(-1.0))) || any(greaterThan(q, uDims))) break;
    tau += max(textureLod(uGrid, (q + vec3(0.5)) / uDims, 0.0).r, 0.0);
  }
  imageStore(uOut, id, vec4(exp(-tau * uStepVox * uExt * uVoxel)));
}
)GLSL";

}  // namespace shaders
}  // namespace render
}  // namespace fiv
