#include "egl_context.h"

#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <cstring>
#include <sstream>
#include <vector>

#ifndef EGL_PLATFORM_SURFACELESS_MESA
#define EGL_PLATFORM_SURFACELESS_MESA 0x31DD
#endif

namespace fiv {
namespace render {

namespace {

std::string eglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    default: {
      std::ostringstream s;
      s << "EGL error 0x" << std::hex << e;
      return s.str();
    }
  }
}

bool hasToken(const char* list, const char* token) {
  if (!list) return false;
  const std::size_t n = std::strlen(token);
  for (const char* p = list; (p = std::strstr(p, token)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

struct Candidate {
  std::string name;
  EGLenum platform;
  void* native;
  bool hardware;
  std::string device;
};

}  // namespace

std::string BackendInfo::summary() const {
  std::ostringstream s;
  s << platform;
  if (!device.empty()) s << " [" << device << "]";
  s << ": " << gl_vendor << " / " << gl_renderer << " / " << gl_version;
  return s.str();
}

bool parseEglPlatform(const std::string& name, EglPlatform* platform) {
  if (name == "auto") *platform = EglPlatform::kAuto;
  else if (name == "device") *platform = EglPlatform::kDevice;
  else if (name == "surfaceless") *platform = EglPlatform::kSurfaceless;
  else return false;
  return true;
}

std::unique_ptr<EglContext> EglContext::create(EglPlatform which, std::string* error) {
  std::ostringstream tried;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client_ext) {
    if (error)
      *error = "no EGL client extensions (libEGL found no vendor library: install libegl-mesa0 + libgl1-mesa-dri for "
               "Mesa/llvmpipe, or the NVIDIA driver's EGL library for a GPU; an X server is not needed)";
    return nullptr;
  }
  auto getPlatformDisplay =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto queryDeviceString =
      reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (!getPlatformDisplay || !hasToken(client_ext, "EGL_EXT_platform_base")) {
    if (error)
      *error = std::string("EGL lacks EGL_EXT_platform_base (client extensions: '") + client_ext +
               "'): libEGL found no usable vendor library; install libegl-mesa0 + libgl1-mesa-dri (Mesa, llvmpipe) "
               "or the NVIDIA driver's EGL library; an X server is not needed";
    return nullptr;
  }

  // Candidates in order: hardware devices, Mesa surfaceless, software devices.
  std::vector<Candidate> hardware, software, surfaceless;
  const bool device_ok = hasToken(client_ext, "EGL_EXT_platform_device") && queryDevices && queryDeviceString;
  if (which != EglPlatform::kSurfaceless) {
    if (!device_ok) {
      tried << "EGL devices: EGL_EXT_platform_device/EGL_EXT_device_enumeration not offered; ";
    } else {
      EGLDeviceEXT devices[16];
      EGLint n = 0;
      if (!queryDevices(16, devices, &n) || n == 0) {
        tried << "EGL devices: eglQueryDevicesEXT found none (" << eglErrorName(eglGetError()) << "); ";
      }
      for (EGLint i = 0; i < n; ++i) {
        const char* ext = queryDeviceString(devices[i], EGL_EXTENSIONS);
        const bool soft = hasToken(ext, "EGL_MESA_device_software");
        std::string desc = ext ? ext : "";
        if (hasToken(ext, "EGL_EXT_device_drm")) {
          const char* file = queryDeviceString(devices[i], EGL_DRM_DEVICE_FILE_EXT);
          if (file) desc = std::string(file) + " " + desc;
        }
        std::ostringstream name;
        name << "EGL device " << i << (soft ? " (software)" : " (hardware)");
        (soft ? software : hardware).push_back({name.str(), EGL_PLATFORM_DEVICE_EXT, devices[i], !soft, desc});
      }
    }
  }
  if (which != EglPlatform::kDevice) {
    if (hasToken(client_ext, "EGL_MESA_platform_surfaceless"))
      surfaceless.push_back({"Mesa surfaceless", EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, false, ""});
    else
      tried << "Mesa surfaceless: EGL_MESA_platform_surfaceless not offered (no Mesa EGL vendor); ";
  }
  std::vector<Candidate> order = hardware;
  order.insert(order.end(), surfaceless.begin(), surfaceless.end());
  order.insert(order.end(), software.begin(), software.end());

  for (const Candidate& c : order) {
    EGLDisplay dpy = getPlatformDisplay(c.platform, c.native, nullptr);
    if (dpy == EGL_NO_DISPLAY) {
      tried << c.name << ": no display (" << eglErrorName(eglGetError()) << "); ";
      continue;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) {
      tried << c.name << ": eglInitialize failed (" << eglErrorName(eglGetError()) << "); ";
      continue;
    }
    const char* dpy_ext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!hasToken(dpy_ext, "EGL_KHR_surfaceless_context")) {
      tried << c.name << ": no EGL_KHR_surfaceless_context; ";
      eglTerminate(dpy);
      continue;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      tried << c.name << ": desktop OpenGL API not available (" << eglErrorName(eglGetError()) << "); ";
      eglTerminate(dpy);
      continue;
    }
    EGLConfig config = nullptr;
    if (!hasToken(dpy_ext, "EGL_KHR_no_config_context")) {
      const EGLint attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint num = 0;
      if (!eglChooseConfig(dpy, attribs, &config, 1, &num) || num < 1) {
        tried << c.name << ": no OpenGL-renderable config; ";
        eglTerminate(dpy);
        continue;
      }
    }
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, ctx_attribs);
    if (ctx == EGL_NO_CONTEXT) {
      tried << c.name << ": no OpenGL 4.3 core context (" << eglErrorName(eglGetError()) << "); ";
      eglTerminate(dpy);
      continue;
    }
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
      tried << c.name << ": eglMakeCurrent failed (" << eglErrorName(eglGetError()) << "); ";
      eglDestroyContext(dpy, ctx);
      eglTerminate(dpy);
      continue;
    }
    std::unique_ptr<EglContext> out(new EglContext());
    out->display_ = dpy;
    out->context_ = ctx;
    out->info_.platform = c.name;
    out->info_.device = c.device;
    out->info_.hardware = c.hardware;
    auto str = [](GLenum e) {
      const GLubyte* s = glGetString(e);
      return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
    };
    out->info_.gl_vendor = str(GL_VENDOR);
    out->info_.gl_renderer = str(GL_RENDERER);
    out->info_.gl_version = str(GL_VERSION);
    if (out->info_.gl_renderer.find("llvmpipe") != std::string::npos ||
        out->info_.gl_renderer.find("softpipe") != std::string::npos)
      out->info_.hardware = false;
    out->release();
    return out;
  }
  if (error) {
    std::string t = tried.str();
    if (order.empty() && t.empty()) t = "no EGL platform to try; ";
    *error = "no headless EGL display with OpenGL 4.3 core: " + t +
             "need Mesa's EGL (libegl-mesa0, libgl1-mesa-dri: llvmpipe) or a GPU driver's EGL (NVIDIA); "
             "no X server or DISPLAY is needed";
  }
  return nullptr;
}

EglContext::~EglContext() {
  if (display_) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_) eglDestroyContext(display_, context_);
    // The display is not terminated: EGL displays are process-wide per platform/device and
    // another Compositor may share it.
  }
}

bool EglContext::makeCurrent(std::string* error) {
  if (eglGetCurrentContext() == context_) return true;
  if (!eglBindAPI(EGL_OPENGL_API) || !eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    if (error) *error = "eglMakeCurrent failed: " + eglErrorName(eglGetError());
    return false;
  }
  return true;
}

void EglContext::release() { eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }

}  // namespace render
}  // namespace fiv
