// Private to the render stage: a headless EGL display + OpenGL 4.3+ core context, no surface.
#pragma once

#include "fluid_in_video/render/compositor.h"

#include <memory>
#include <string>

namespace fiv {
namespace render {

class EglContext {
 public:
  // Tries the platforms in the order EglPlatform says; null with *error listing every attempt.
  static std::unique_ptr<EglContext> create(EglPlatform platform, std::string* error);
  ~EglContext();

  // Bind / unbind the context on the calling thread.
  bool makeCurrent(std::string* error);
  void release();

  const BackendInfo& info() const { return info_; }

 private:
  EglContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  BackendInfo info_;
};

}  // namespace render
}  // namespace fiv
