// fiv_batch: the whole pipeline on a bag, without a ROS master (fluid_in_video/pipeline).
//
//   fiv_batch --bag bags/walker.bag --out /tmp/out [--fluid water|honey|smoke] [--scene SCENE.yaml]
//             [--segmentation background_cut|mog2] [--stereo graphcut|sgbm] [--flow METHOD]
//             [--frames N] [--config DIR] [--threads on|off] [--meshes DIR] [--png DIR] [--export DIR]
//
// The options mirror pipeline.launch's arguments; the parameters are config/*.yaml
// (pipeline_config.h). Writes OUT/composite.mp4 and OUT/stats.md (per-stage ms/frame); --meshes:
// the object mesh of each frame as DIR/object_NNNNNN.ply, --png: each composite frame, --export:
// each frame for Blender / Houdini (docs/export.md; the files of pipeline.launch export_dir:=).
// One updating progress line on stderr (frames, fps, ETA).
#include "bag_frames.h"

#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/export/frame_exporter.h"
#include "fluid_in_video/pipeline/offline_pipeline.h"
#include "fluid_in_video/pipeline/pipeline_config.h"
#include "fluid_in_video/video/video_file_writer.h"
#include "tools/common/cli.h"

#include <ros/package.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>

namespace {

using Clock = std::chrono::steady_clock;

// The first `first` messages per key, then every 10th (a throttle per cause: the key without its
// numbers).
void logOnce(std::string key, const std::string& what, int first = 3) {
  static std::map<std::string, int> seen;
  key.erase(std::remove_if(key.begin(), key.end(), [](char c) { return (c >= '0' && c <= '9') || c == '.'; }), key.end());
  const int n = ++seen[key];
  if (n <= first || n % 10 == 0) std::fprintf(stderr, "\nfiv_batch: %s (%d so far)\n", what.c_str(), n);
}

// As fiv_stats_summary: frames = processed, dropped counted apart, mean over processed.
struct StageTime {
  unsigned frames = 0, dropped = 0;
  double total_ms = 0, max_ms = 0, total_cpu_ms = 0;
  void add(double ms, bool ok, double cpu_ms = 0) {
    (ok ? frames : dropped)++;
    total_ms += ms;
    total_cpu_ms += cpu_ms;
    max_ms = std::max(max_ms, ms);
  }
};

void logStage(const fiv::pipeline::StageRecord& r, double stamp) {
  for (const fiv::StageNote& n : r.notes) {
    if (n.level == fiv::StageNote::Level::kDebug) continue;
    const std::string text = r.stage + ": " + n.text;
    if (n.repeats) logOnce(text, text);
    else std::fprintf(stderr, "\nfiv_batch: %s\n", text.c_str());
  }
  if (r.ran && r.status == fiv::StageStatus::kDropped)
    logOnce(r.stage + ": dropped: " + r.reason, r.stage + ": frame " + std::to_string(stamp) + " dropped: " + r.reason, 1);
}

std::string progressLine(int done, int total, double seconds) {
  const double fps = seconds > 0 ? done / seconds : 0.0;
  const double eta = fps > 0 ? (total - done) / fps : 0.0;
  const int width = 30, filled = total > 0 ? width * done / total : 0;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "\r[%s%s] %d/%d frames  %.2f fps  ETA %.0f s   ", std::string(filled, '#').c_str(),
                std::string(width - filled, '.').c_str(), done, total, fps, eta);
  return buf;
}

// One frame for Blender / Houdini, in the world frame, as the Exporter nodelet writes it:
// camera and image on every frame, the object mesh when completed, the fluid when it stepped.
// Before a world frame is estimated (a bag without fiv_world) the world is the camera frame.
void exportFrame(fiv::exporting::FrameExporter* ex, const fiv::pipeline::FrameResult& r,
                 const Eigen::Isometry3d& world_from_camera, const std::string& world_frame) {
  const auto check = [](const char* kind, const std::string& error) {
    if (!error.empty()) logOnce(std::string("export ") + kind, std::string("export: ") + kind + ": " + error);
  };
  fiv::exporting::CameraExport c;
  c.width = r.camera.width;
  c.height = r.camera.height;
  c.K << r.camera.fx, 0, r.camera.cx, 0, r.camera.fy, r.camera.cy, 0, 0, 1;
  c.world_from_camera = world_from_camera;
  c.world_frame = world_frame;
  check("camera", ex->writeCamera(r.stamp, c));
  if (!r.left.empty()) check("image", ex->writeImage(r.stamp, r.left));
  if (r.have_object) {
    fiv::Mesh mesh = r.object_mesh;
    fiv::transformMesh(world_from_camera.linear().cast<float>(), world_from_camera.translation().cast<float>(), &mesh);
    check("objects", ex->writeObjects(r.stamp, mesh));
  }
  if (r.fluid_volume) {
    check("fluid", ex->writeFluidGrid(r.stamp, *r.fluid_volume));
    if (r.fluid_volume->quantity == "level_set") check("liquid surface", ex->writeLiquidSurface(r.stamp, r.fluid_surface));
  }
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  fiv::pipeline::PipelineConfig cfg;
  // The package's config/ through the package path (the source tree in devel, share/ in an install).
  const std::string package_dir = ros::package::getPath("fluid_in_video");
  cfg.config_dir = package_dir.empty() ? "" : package_dir + "/config";
  std::string bag_path, out_dir, mesh_dir, png_dir, export_dir, threads;
  int max_frames = -1;
  fiv::cli::Parser cli("fiv_batch",
                       "usage: fiv_batch --bag BAG --out DIR [options]\n"
                       "  The whole pipeline on a bag without a ROS master; the options mirror pipeline.launch's.\n");
  cli.add()("bag", po::value(&bag_path)->required(), "contract bag (/stereo/{left,right}/image_raw, camera_info, /tf_static)")
           ("out", po::value(&out_dir)->required(), "output folder (created): composite.mp4, stats.md")
           ("fluid", po::value(&cfg.fluid)->default_value("water"), "fluid preset: water | honey | smoke")
           ("scene", po::value(&cfg.scene)->default_value(""), "scene YAML (\"\" = scene_default / _smoke: placed in the footage)")
           ("segmentation", po::value(&cfg.segmentation)->default_value(""), "background_cut | mog2 (\"\" = the YAML's)")
           ("stereo", po::value(&cfg.stereo)->default_value(""), "graphcut | sgbm (\"\" = graphcut)")
           ("flow", po::value(&cfg.flow)->default_value(""), "optical-flow back end (\"\" = the YAML's)")
           ("frames", po::value(&max_frames)->default_value(-1), "stop after N stereo pairs (-1 = all)")
           ("config", po::value(&cfg.config_dir)->default_value(cfg.config_dir),
            "folder of the stage YAML files (default: the package's config/, found through ROS_PACKAGE_PATH)")
           ("threads", po::value(&threads)->default_value("on"), "on: one thread per stage across frames | off")
           ("meshes", po::value(&mesh_dir)->default_value(""), "also each frame's object mesh as DIR/object_NNNNNN.ply")
           ("png", po::value(&png_dir)->default_value(""), "also each composite frame as DIR/composite_NNNNNN.png")
           ("export", po::value(&export_dir)->default_value(""),
            "also each frame for Blender / Houdini into DIR: objects PLY, liquid .vdb + PLY, smoke .vdb, camera JSON, image");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (threads != "on" && threads != "off") return cli.usageError("--threads must be on or off");
  if (cfg.config_dir.empty())
    return cli.usageError("package fluid_in_video not on ROS_PACKAGE_PATH (source its setup.bash) and no --config DIR");
  for (const std::string& d : {out_dir, mesh_dir, png_dir})
    if (!d.empty()) ::mkdir(d.c_str(), 0755);

  fiv::pipeline::PipelineParams params;
  const std::string perr = fiv::pipeline::loadPipelineParams(cfg, &params);
  if (!perr.empty()) return std::fprintf(stderr, "fiv_batch: parameters: %s\n", perr.c_str()), 2;

  fiv::batch::BagFrames bag;
  std::string err;
  if (!bag.open(bag_path, &err)) return std::fprintf(stderr, "fiv_batch: %s\n", err.c_str()), 1;
  int total = bag.pairs();
  if (max_frames > 0) total = std::min(total, max_frames);
  if (total == 0) return std::fprintf(stderr, "fiv_batch: no stereo pairs in %s\n", bag_path.c_str()), 1;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  // Without one in the bag, the pipeline estimates it from the background's floor (one line).
  const bool world_given = bag.worldFromCamera(params.fluid.world_frame, &world_from_camera, &err);

  std::unique_ptr<fiv::exporting::FrameExporter> exporter;
  if (!export_dir.empty()) {
    fiv::exporting::ExportParams ep;
    ep.dir = export_dir;
    ep.world_frame = params.fluid.world_frame;
    exporter = std::make_unique<fiv::exporting::FrameExporter>(ep);
    if (!exporter->ok()) return std::fprintf(stderr, "fiv_batch: --export: %s\n", exporter->error().c_str()), 1;
  }

  fiv::video::VideoWriterParams vp;
  vp.path = out_dir + "/composite.mp4";
  fiv::video::VideoFileWriter writer(vp);
  std::map<std::string, StageTime> stats;
  int done = 0;
  const auto t_start = Clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - t_start).count(); };
  auto sink = [&](fiv::pipeline::FrameResult&& r) {
    for (const fiv::pipeline::StageRecord& s : r.stages) {
      logStage(s, r.stamp);
      stats[s.stage].add(s.ms, s.ran && s.status != fiv::StageStatus::kDropped, s.cpu_ms);
    }
    const auto t0 = Clock::now();
    std::string werr;
    const bool wok = writer.write(r.composite, &werr);
    if (!wok) logOnce("video", "video_writer: " + werr);
    stats["video_writer"].add(std::chrono::duration<double, std::milli>(Clock::now() - t0).count(), wok);
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu", r.index);
    if (!mesh_dir.empty() && r.have_object && !fiv::writePly(mesh_dir + "/object_" + name + ".ply", r.object_mesh, false, &werr))
      logOnce("meshes", "mesh not written: " + werr);
    if (exporter) {
      const auto te = Clock::now();
      exportFrame(exporter.get(), r, r.world_from_camera, params.fluid.world_frame);
      stats["export"].add(std::chrono::duration<double, std::milli>(Clock::now() - te).count(), true);
    }
    if (!png_dir.empty()) {
      cv::Mat bgr;
      cv::cvtColor(r.composite, bgr, cv::COLOR_RGB2BGR);
      cv::imwrite(png_dir + "/composite_" + name + ".png", bgr);
    }
    ++done;
    std::fprintf(stderr, "%s", progressLine(done, total, seconds()).c_str());
  };

  fiv::pipeline::PipelineOptions options;
  options.threads = threads == "on";
  options.world_given = world_given;
  options.how_to_give_world = "a bag whose /tf_static has " + params.fluid.world_frame + " -> stereo_left_optical";
  options.fluid_surface = exporter != nullptr;
  fiv::pipeline::OfflinePipeline pipe(params, world_from_camera, options, sink);
  if (!pipe.error().empty()) std::fprintf(stderr, "fiv_batch: %s\n", pipe.error().c_str());
  if (pipe.compositorBackend().empty())
    std::fprintf(stderr, "fiv_batch: cannot render (%s): frames pass through unchanged (counted as dropped)\n",
                 pipe.compositorError().c_str());
  else
    std::fprintf(stderr, "fiv_batch: compositor %s\n", pipe.compositorBackend().c_str());
  std::fprintf(stderr, "%s", progressLine(0, total, 0).c_str());
  bag.read(max_frames, [&](fiv::pipeline::PipelineFrame&& f) { pipe.push(std::move(f)); },
           [](const std::string& key, const std::string& what) { logOnce(key, what); });
  pipe.finish();
  const double wall_s = seconds();
  std::fprintf(stderr, "\n");
  if (!writer.close(&err)) std::fprintf(stderr, "fiv_batch: video not closed cleanly: %s\n", err.c_str());

  std::ofstream md(out_dir + "/stats.md");
  // CPU: the process's (every thread's) time in the stage, the stage's own only when one runs at a time.
  md << "| stage | frames | dropped | mean ms/frame | max ms/frame | CPU ms/frame (threads off) |\n"
        "|---|---|---|---|---|---|\n";
  for (const auto& kv : stats) {
    const unsigned all = kv.second.frames + kv.second.dropped;
    char cpu[32] = "-";
    if (!options.threads && all && kv.first != "video_writer" && kv.first != "export")
      std::snprintf(cpu, sizeof(cpu), "%.1f", kv.second.total_cpu_ms / all);
    char line[256];
    std::snprintf(line, sizeof(line), "| %s | %u | %u | %.1f | %.1f | %s |\n", kv.first.c_str(), kv.second.frames,
                  kv.second.dropped, kv.second.frames ? kv.second.total_ms / kv.second.frames : 0.0, kv.second.max_ms,
                  cpu);
    md << line;
  }
  char tail[320];
  std::snprintf(tail, sizeof(tail), "\nfiv_batch: %d frames in %.2f s (%.2f fps), threads %s, fluid %s (pressure %s), scene %s\n",
                done, wall_s, done / std::max(wall_s, 1e-9), threads.c_str(), cfg.fluid.c_str(),
                params.fluid.fluid.pressure_solver == fiv::fluid::PressureSolver::kMultigrid ? "mgpcg" : "icpcg",
                fiv::pipeline::sceneFile(cfg).c_str());
  md << tail;
  std::fprintf(stderr, "%s", tail + 1);
  std::fprintf(stderr, "fiv_batch: wrote %s/composite.mp4 (%d frames) and %s/stats.md\n", out_dir.c_str(),
               writer.frames(), out_dir.c_str());
  return done > 0 && writer.frames() == done ? 0 : 1;
}
