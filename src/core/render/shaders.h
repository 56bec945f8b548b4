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
uniform sampler2D uDepth;    // R32F scene depth (m), 1e30 where nothing is known; level L > 0 holds the
                             // minimum over blocks of 2^L x 2^L pixels (image padded with 1e30)
uniform int uMaxLevel;       // coarsest level of uDepth
uniform sampler3D uGrid;     // R32F fluid grid, trilinear, border = the grid's background value
uniform vec4 uIntr;          // fx fy cx cy (pixels)
uniform vec2 uSize;          // width height (pixels)
uniform mat3 uC2G;           // camera -> grid rotation
uniform vec3 uC2Gt;          // camera -> grid translation
uniform mat3 uG2C;           // grid -> camera rotation
uniform vec3 uOrigin;        // centre of voxel (0,0,0), grid frame
uniform float uVoxel;        // voxel edge (m)
uniform vec3 uDims;          // nx ny nz
uniform vec3 uBoxMin;        // grid frame: outside [uBoxMin, uBoxMax] nothing is drawn
uniform vec3 uBoxMax;
uniform vec3 uTcLo;          // texture coordinates are clamped to [uTcLo, uTcHi]: the edge cells of a face whose
uniform vec3 uTcHi;          // limit is inside [0, 1] continue beyond it (an open side of the domain)
uniform float uNear;         // m
uniform vec3 uLightDir;      // camera frame, unit, towards the light
uniform vec3 uLightRGB;
layout(location = 0) out vec4 fragColor;
layout(location = 1) out float fragFluidDepth;  // z (m) of the first liquid surface seen, 0 = none

vec2 project(vec3 p) { return vec2(uIntr.x * p.x / p.z + uIntr.z, uIntr.y * p.y / p.z + uIntr.w); }
bool onScreen(vec2 uv) { return all(greaterThanEqual(uv, vec2(-0.5))) && all(lessThan(uv, uSize - vec2(0.5))); }
vec3 frameColour(vec2 uv) { return textureLod(uFrame, (uv + vec2(0.5)) / uSize, 0.0).rgb; }
float sceneDepth(vec2 uv) {
  ivec2 ij = clamp(ivec2(floor(uv + vec2(0.5))), ivec2(0), ivec2(uSize) - ivec2(1));
  return texelFetch(uDepth, ij, 0).r;
}
// Scene depth at uv interpolated bilinearly between pixel centres where the four agree within the
// discontinuity threshold (a smooth surface), else the pixel's own (a depth edge stays sharp).
float smoothDepth(vec2 uv, float thr) {
  vec2 p = clamp(uv, vec2(0.0), uSize - vec2(1.0));
  vec2 f = p - floor(p);
  // The four pixel centres around p in one gather (the padding repeats the image's last row
  // and column, as a clamp of the index would).
  vec4 g4 = textureGather(uDepth, (floor(p) + vec2(1.0)) / vec2(textureSize(uDepth, 0)));
  float a = g4.w, b = g4.z, c = g4.x, d = g4.y;
  if (max(max(a, b), max(c, d)) - min(min(a, b), min(c, d)) > thr) return sceneDepth(uv);
  return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}
vec3 gridTexcoordUnclamped(vec3 pc) { return ((uC2G * pc + uC2Gt - uOrigin) / uVoxel + vec3(0.5)) / uDims; }
vec3 gridTexcoord(vec3 pc) { return clamp(gridTexcoordUnclamped(pc), uTcLo, uTcHi); }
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

// FIV_MASK_PASS 1 (with FIV_MISS discard) compiles only the primary ray's search: the pixels whose
// ray meets the liquid survive (they set the stencil) and keep where the search ended in uHit; 0
// (FIV_MISS return) is the whole shading, from that search's end.
constexpr const char* kLiquid = R"GLSL(
#if FIV_MASK_PASS
layout(location = 2) out vec4 fragHit;  // the search's last step before the crossing: t, phi, tn, pn
uniform sampler3D uSkip;     // R32F per brick of uSkipBrick^3 voxels: m within which the field has no zero
uniform float uSkipBrick;
uniform vec3 uSkipLo;        // the bricks' box in grid coordinates (voxel units)
uniform vec3 uSkipHi;
// The empty-space bound at pc (render/empty_space.h), read as emptySpaceDistance() reads it.
float skipDistance(vec3 pc) {
  vec3 q = clamp((uC2G * pc + uC2Gt - uOrigin) / uVoxel, uSkipLo, uSkipHi);
  ivec3 c = min(ivec3((q - uSkipLo) / uSkipBrick), textureSize(uSkip, 0) - ivec3(1));
  return texelFetch(uSkip, c, 0).r;
}
#else
uniform sampler2D uHit;      // RGBA32F, the mask pass's fragHit
#endif
uniform float uIor;
uniform vec3 uAbsorption;    // 1/m
uniform float uReflScale;
uniform float uSpecular;
uniform float uShininess;
uniform int uMaxTrace;
uniform float uMinStep;      // m
uniform float uEps;          // m, offset of secondary ray origins from the surface
uniform int uMaxBounces;
uniform float uMarchStep;    // m, longest step of the fixed march
uniform float uMarchPx;      // px, screen-space advance per step of the fixed march
uniform int uMaxMarch;       // march steps per secondary ray
uniform int uBisect;         // refinements of a hit
uniform int uBias;
uniform float uDiscThr;      // m
uniform float uFarOffset;    // px

// Outward unit normal of the level set at pc (camera frame): tetrahedral differences one voxel
// apart (four samples); zero where the gradient vanishes. The taps are clamped, not the point:
// beyond a continued face the field is constant along its normal, so that component is 0 there
// (a clamped point would difference the edge cells against the next ones in).
vec3 surfaceNormal(vec3 pc) {
  vec3 tc = gridTexcoordUnclamped(pc);
  vec3 h = vec3(1.0) / uDims;
  const vec2 k = vec2(1.0, -1.0);
  vec3 g = k.xyy * textureLod(uGrid, clamp(tc + k.xyy * h, uTcLo, uTcHi), 0.0).r +
           k.yyx * textureLod(uGrid, clamp(tc + k.yyx * h, uTcLo, uTcHi), 0.0).r +
           k.yxy * textureLod(uGrid, clamp(tc + k.yxy * h, uTcLo, uTcHi), 0.0).r +
           k.xxx * textureLod(uGrid, clamp(tc + k.xxx * h, uTcLo, uTcHi), 0.0).r;
  float l = length(g);
  return l > 1e-20 ? uG2C * (g / l) : vec3(0.0);
}

// Zero of the field on o + t d between ta (value fa) and tb (value fb, other sign): false
// position with the Illinois correction.
float refineCrossing(vec3 o, vec3 d, float ta, float fa, float tb, float fb) {
  int side = 0;
  for (int k = 0; k < uBisect; ++k) {
    float tm = fb != fa ? (ta * fb - tb * fa) / (fb - fa) : 0.5 * (ta + tb);
    float fm = field(o + tm * d);
    if ((fm > 0.0) == (fa > 0.0)) {
      ta = tm; fa = fm;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      tb = tm; fb = fm;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
  }
  return fb != fa ? (ta * fb - tb * fa) / (fb - fa) : 0.5 * (ta + tb);
}

// Where a secondary ray met the scene: the video colour to take.
struct SceneHit {
  float t;    // ray parameter of the hit
  vec2 uv;    // pixel whose colour is taken (the far side of a depth discontinuity with the bias)
};

// Step of the fixed march at p along d: moves the projection by about uMarchPx pixels, within
// [1 mm, uMarchStep].
float sceneStep(vec3 p, vec3 d) {
  float z = max(p.z, uNear);
  vec2 rate = uIntr.xy * abs(d.xy * z - p.xy * d.z) / (z * z);
  return clamp(uMarchPx / max(max(rate.x, rate.y), 1e-6), 0.001, uMarchStep);
}

// Fixed march: o + t d is in front of the scene at lo and behind it at hi: bisection, then the
// hit, or the far side when the bracket ends on a depth discontinuity.
SceneHit resolveBracket(vec3 o, vec3 d, float lo, float hi) {
  for (int k = 0; k < uBisect; ++k) {
    float m = 0.5 * (lo + hi);
    vec3 p = o + m * d;
    if (p.z >= sceneDepth(project(p))) hi = m; else lo = m;
  }
  vec3 pl = o + lo * d, ph = o + hi * d;
  vec2 ul = project(pl), uh = project(ph);
  float zl = sceneDepth(ul), zh = sceneDepth(uh);
  SceneHit h;
  h.t = hi;
  h.uv = uh;
  if (uBias != 0 && (ph.z - zh) > uDiscThr && (zl - zh) > uDiscThr) {
    vec2 s = uh - ul;
    float ls = length(s);
    h.uv = ul - (ls > 1e-9 ? s / ls : vec2(0.0)) * uFarOffset;
  }
  return h;
}

// First point of o + t d, t in [t0, t1], at or behind the scene depth map. Returns 1 with *h, 0
// when there is none in the interval, 2 when the ray left the view (or the march budget ran
// out) first, h.t then being where. *last: the projection where the ray was last seen in front
// of the scene.
//
// Hierarchical (FIV_HIERARCHICAL_MARCH, defined 1 or 0 before this source: llvmpipe runs both sides
// of a branch, so the march not chosen is not compiled in): the segment is walked in screen space (its projection is a line along
// which 1/z is linear). Every pixel is a column of constant depth, so the hit inside a pixel is
// exact; a block of 2^L x 2^L pixels is crossed in one step when the segment stays in front of
// the block's minimum depth over its whole passage.
int marchScene(vec3 o, vec3 d, float t0, float t1, inout int budget, inout vec2 last, out SceneHit h) {
  h.t = t1;
  h.uv = last;
#if !FIV_HIERARCHICAL_MARCH
  {
    float tPrev = t0;
    h.t = t0;
    // The loop only finds the bracket; its refinement runs once after it (in SIMD lanes a
    // refinement inside the loop runs once per iteration in which any lane hits).
    int status = 2;
    float tHit = t0;
    while (budget > 0) {
      --budget;
      float t = min(tPrev + sceneStep(o + tPrev * d, d), t1);
      vec3 p = o + t * d;
      if (p.z <= uNear) break;
      vec2 uv = project(p);
      if (!onScreen(uv)) break;
      if (p.z >= sceneDepth(uv)) {
        status = 1;
        tHit = t;
        break;
      }
      last = uv;
      tPrev = t;
      h.t = t;
      if (t >= t1) {
        status = 0;
        break;
      }
    }
    if (status == 1) h = resolveBracket(o, d, tPrev, tHit);
    return status;
  }
#else
  vec3 A = o + t0 * d;
  h.t = t0;
  if (A.z <= uNear) return 2;
  bool ends_near = false;  // the segment is cut where it reaches the near plane
  if (o.z + t1 * d.z < uNear) {
    t1 = (uNear - o.z) / d.z;
    ends_near = true;
  }
  vec3 B = o + t1 * d;
  vec2 a = project(A), ab = project(B) - a;
  if (!onScreen(a)) return 2;
  float ia = 1.0 / A.z, dia = 1.0 / B.z - ia;
  // Where the projection leaves the image.
  float sEnd = 1.0;
  bool leaves = ends_near;
  for (int k = 0; k < 2; ++k) {
    if (ab[k] == 0.0) continue;
    float se = ((ab[k] > 0.0 ? uSize[k] - 0.5 : -0.5) - a[k]) / ab[k];
    if (se < sEnd) {
      sEnd = max(se, 0.0);
      leaves = true;
    }
  }
  float len = length(ab);
  vec2 dir = len > 0.0 ? ab / len : vec2(0.0);
  float sEps = len > 0.0 ? 0.01 / len : 1.0;  // a hundredth of a pixel past a block's edge
  int level = 0;
  float s = 0.0, se = 0.0, zs = 0.0, z = 0.0;
  vec2 uv = a;
  // The loop only finds the pixel whose depth is reached; the hit inside it is resolved once
  // after the loop (in SIMD lanes, work inside the loop runs once per iteration in which any
  // lane gets there).
  int status = 2;
  bool reachedEnd = false;
  while (budget > 0) {
    --budget;
    uv = a + s * ab;
    z = 1.0 / (ia + s * dia);
    ivec2 cell = clamp(ivec2(floor(uv + vec2(0.5))), ivec2(0), ivec2(uSize) - ivec2(1)) >> level;
    float size = float(1 << level);
    se = sEnd;
    for (int k = 0; k < 2; ++k) {
      if (ab[k] == 0.0) continue;
      float edge = float(ab[k] > 0.0 ? cell[k] + 1 : cell[k]) * size - 0.5;
      se = min(se, (edge - a[k]) / ab[k]);
    }
    se = max(se, s);
    zs = texelFetch(uDepth, cell, level).r;
    if (max(z, 1.0 / (ia + se * dia)) < zs) {  // in front of the whole block
      last = a + se * ab;
      if (se >= sEnd) {
        status = leaves ? 2 : 0;
        reachedEnd = true;
        break;
      }
      s = se + sEps;
      level = min(level + 1, uMaxLevel);
      continue;
    }
    if (level > 0) {
      --level;
      continue;
    }
    status = 1;  // this pixel's depth is reached within [s, se]
    break;
  }
  if (status != 1) {
    if (reachedEnd) {
      float ze = 1.0 / (ia + se * dia);
      h.t = t0 + (t1 - t0) * (B.z != A.z ? (ze - A.z) / (B.z - A.z) : se);
    }
    return status;
  }
  bool entered_behind = z >= zs;
  float sh = entered_behind || dia == 0.0 ? s : clamp((1.0 / zs - ia) / dia, s, se);
  // Behind the pixel by more than the threshold on entering it, coming from a much farther
  // pixel: the ray passed behind a nearer surface's edge. Bias to the far side.
  bool far_side = uBias != 0 && entered_behind && s > 0.0 && z - zs > uDiscThr &&
                  sceneDepth(uv - 0.5 * dir) - zs > uDiscThr;
  if (!far_side && uBisect > 0) {
    // On a smooth surface the hit is refined against the depth interpolated between pixel
    // centres (a slanted floor is not a staircase of pixel columns): bisection over the pixel
    // and the one before it, where the ray crosses the interpolated depth.
    float sa = max(s - sEps * 100.0, 0.0), sb = se;
    float fa = 1.0 / (ia + sa * dia) - smoothDepth(a + sa * ab, uDiscThr);
    float fb = 1.0 / (ia + sb * dia) - smoothDepth(a + sb * ab, uDiscThr);
    if (fa < 0.0 && fb >= 0.0) {
      for (int k = 0; k < uBisect; ++k) {
        float sm = 0.5 * (sa + sb);
        if (1.0 / (ia + sm * dia) - smoothDepth(a + sm * ab, uDiscThr) >= 0.0) sb = sm; else sa = sm;
      }
      sh = sb;
    }
  }
  float zh = 1.0 / (ia + sh * dia);
  h.t = t0 + (t1 - t0) * (B.z != A.z ? (zh - A.z) / (B.z - A.z) : sh);
  h.uv = far_side ? uv - dir * uFarOffset : a + sh * ab;
  return 1;
#endif
}

// Colour seen along o + t d (camera frame, in air).
vec3 traceScene(vec3 o, vec3 d) {
  vec2 last = o.z > uNear ? project(o) : uSize * 0.5;
  int budget = uMaxMarch;
  SceneHit h;
  if (marchScene(o, d, 0.0, 1e3, budget, last, h) == 1) return frameColour(h.uv);
  // Left the view (or ran out of steps): the colour where it was last seen.
  return frameColour(clamp(last, vec2(0.0), uSize - vec2(1.0)));
}

// Colour seen along o + t d from just inside the liquid: the ray meets the scene inside the
// liquid, or leaves it (Snell out into the air, or total internal reflection). pathLen: length
// travelled inside the liquid (for the absorption). Per straight piece: where the ray meets the
// scene (or leaves the view), then sphere tracing inside the liquid up to there.
vec3 traceLiquid(vec3 o, vec3 d, out float pathLen) {
  pathLen = 0.0;
  for (int bounces = 0;; ++bounces) {
    int budget = uMaxMarch;
    vec2 last = o.z > uNear ? project(o) : uSize * 0.5;
    SceneHit h;
    int status = marchScene(o, d, 0.0, 1e3, budget, last, h);
    float tEnd = h.t;
    float t = 0.0, phi = field(o);
    bool exits = false;
    float tn = 0.0, phin = phi;
    for (int i = 0; i < uMaxTrace && t < tEnd; ++i) {
      tn = min(t + max(-phi * 0.9, uMinStep), tEnd);
      phin = field(o + tn * d);
      if (phin > 0.0) {
        exits = true;
        break;
      }
      t = tn;
      phi = phin;
    }
    if (!exits) {  // meets the scene inside the liquid, or leaves the view
      pathLen += tEnd;
      return status == 1 ? frameColour(h.uv) : frameColour(clamp(last, vec2(0.0), uSize - vec2(1.0)));
    }
    float te = refineCrossing(o, d, t, phi, tn, phin);
    vec3 pe = o + te * d;
    pathLen += te;
    vec3 n = surfaceNormal(pe);
    if (dot(n, n) < 0.5) n = d;
    if (dot(n, d) < 0.0) n = -n;
    vec3 dout = refract(d, -n, uIor);
    if (dot(dout, dout) > 0.0 || bounces >= uMaxBounces)
      return traceScene(pe + n * (2.0 * uEps), dot(dout, dout) > 0.0 ? dout : d);
    // Total internal reflection: a new piece inside.
    o = pe - n * uEps;
    d = reflect(d, -n);
  }
}

void main() {
  ivec2 ij;
  float tScene;
  vec3 d = primaryRay(ij, tScene);
  vec3 src = texelFetch(uFrame, ij, 0).rgb;
  vec2 box = boxInterval(vec3(0.0), d);
  float t0 = max(box.x, uNear / d.z), t1 = min(box.y, tScene);
  fragColor = vec4(src, 1.0);
  fragFluidDepth = 0.0;
  if (!(t0 < t1)) FIV_MISS;
  // Sphere tracing to the first zero crossing before the scene.
  float t = t0;
  float phi = field(t * d);
  bool inside = phi <= 0.0;  // the camera is in the liquid (or the grid's background is liquid)
  bool hit = false;
  if (!inside) {
    float tn = t, pn = phi;
#if FIV_MASK_PASS
    for (int i = 0; i < uMaxTrace && t < t1; ++i) {
      // Far from the liquid the brick bound steps farther than the band-clamped field can.
      tn = min(t + max(max(phi * 0.9, uMinStep), skipDistance(t * d)), t1);
      pn = field(tn * d);
      if (pn <= 0.0) {
        hit = true;
        break;
      }
      t = tn;
      phi = pn;
    }
    if (!hit) FIV_MISS;
    fragHit = vec4(t, phi, tn, pn);
#else
    // Only pixels the mask pass kept run here (the stencil): its search, not run twice.
    vec4 s = texelFetch(uHit, ij, 0);
    t = s.x;
    phi = s.y;
    tn = s.z;
    pn = s.w;
    t = refineCrossing(vec3(0.0), d, t, phi, tn, pn);
#endif
  }
#if FIV_MASK_PASS
}
#else
  vec3 p = t * d;
  fragFluidDepth = p.z;
  // One trace inside the liquid, from here when the camera is in it, else along the refracted ray
  // (inlined once: llvmpipe would run a second copy for every pixel).
  vec3 colour = vec3(0.0), lo = p, ld = d, r = vec3(0.0);
  float F = 1.0;
  if (!inside) {
    vec3 n = surfaceNormal(p);
    if (dot(n, n) < 0.5) n = -d;
    if (dot(n, d) > 0.0) n = -n;
    // Exact unpolarised Fresnel reflectance, air (1) -> liquid (uIor).
    float cosi = clamp(-dot(d, n), 0.0, 1.0);
    float eta = 1.0 / uIor;
    float sint2 = eta * eta * (1.0 - cosi * cosi);
    if (sint2 < 1.0) {
      float cost = sqrt(1.0 - sint2);
      float rs = (cosi - uIor * cost) / (cosi + uIor * cost);
      float rp = (uIor * cosi - cost) / (uIor * cosi + cost);
      F = 0.5 * (rs * rs + rp * rp);
    }
    F = clamp(F * uReflScale, 0.0, 1.0);
    r = reflect(d, n);
    if (F > 0.0) colour += F * traceScene(p + n * (2.0 * uEps), r);
    lo = p - n * uEps;
    ld = refract(d, n, eta);
  }
  if (inside || F < 1.0) {
    float pathLen;
    vec3 c = traceLiquid(lo, ld, pathLen);
    if (inside) {
      fragColor = vec4(c * exp(-uAbsorption * pathLen), 1.0);
      return;
    }
    colour += (1.0 - F) * c * exp(-uAbsorption * pathLen);
  }
  if (uSpecular > 0.0) colour += uSpecular * uLightRGB * pow(max(dot(r, uLightDir), 0.0), uShininess);
  fragColor = vec4(colour, 1.0);
}
#endif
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
  fragFluidDepth = 0.0;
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
