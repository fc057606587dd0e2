#include "run/session.hpp"

#include "io/xdmf.hpp"
#include "run/frames_observer.hpp"
#include "millsim/commit.hpp"
#include "millsim/version.hpp"

#include <filesystem>
#include <stdexcept>

namespace millsim {

namespace fs = std::filesystem;

RunIdentity identity_of(const Engine& engine, const Scene& scene) { return {kVersion, engine.name(), scene_to_toml(scene)}; }

RunCheckpoint checkpoint_to_resume(const std::string& run_file) {
  const std::string path = checkpoint_path_for(run_file);
  if (!fs::exists(path))
    throw std::runtime_error(run_file + ": no checkpoint " + path +
                             " next to it; only a run started with --checkpoint-every, or stopped by Ctrl-C/SIGTERM, can be resumed "
                             "(a run that finished removes its checkpoint)");
  RunCheckpoint c = read_checkpoint_file(path);
  // Only the version can be checked before the scene is rebuilt from the checkpoint's source.
  if (auto why = identity_mismatch({kVersion, c.identity.engine, c.identity.scene_toml}, c.identity, path))
    throw std::runtime_error(*why);
  return c;
}

std::optional<RunCheckpoint> fitting_checkpoint(const std::string& run_file, const RunIdentity& run) {
  const std::string path = checkpoint_path_for(run_file);
  if (!fs::exists(path) || !fs::exists(run_file)) return std::nullopt;
  try {
    RunCheckpoint c = read_checkpoint_file(path);
    if (!identity_mismatch(run, c.identity, path)) return c;
  } catch (const std::exception&) {  // unreadable: start afresh
  }
  return std::nullopt;
}

Session::Session(Engine& engine, const Scene& scene, const std::string& run_file, const RunCheckpoint* resume,
                 const SessionOptions& options)
    : engine_(engine), scene_(scene), run_file_(run_file), checkpoint_path_(checkpoint_path_for(run_file)), resume_(resume) {
  const RunIdentity run = identity_of(engine, scene);
  if (resume) {
    if (auto why = identity_mismatch(run, resume->identity, checkpoint_path_)) throw std::invalid_argument(*why);
    // The file's attributes only: a run killed while writing its /summary left that group
    // unreadable, and the resume rewrites it.
    const RunAttributes in_file = read_run_file_attributes(run_file);
    if (auto why = identity_mismatch(resume->identity, in_file.identity, "it"))
      throw std::runtime_error(run_file + ": cannot resume into this file: " + *why);
    ResumePoint at = resume->resume_point();
    at.frame_capacity = frames_in_run(scene.run.duration_s, resume->frames_every_s);
    const bool kept = in_file.impacts_kept;
    if (options.keep_impacts && *options.keep_impacts != kept)
      throw std::runtime_error(run_file + ": cannot resume into this file: it was run " + (kept ? "with" : "without") +
                               " its impact table, this run " + (*options.keep_impacts ? "keeps" : "drops") + " it");
    writer_ = H5RunWriter::resume(run_file, at, 4096, options.impact_deflate_level);
  } else {
    writer_ = std::make_unique<H5RunWriter>(
        run_file, RunAttributes{run, utc_timestamp(), scene.run.seed, kCommit, kCompiler, options.keep_impacts.value_or(true)}, 4096,
        options.impact_deflate_level);
  }
  if (options.min_free_bytes > 0) {  // the file could be created; is there room for it to grow?
    std::error_code ec;
    const auto sp = fs::space(fs::absolute(run_file).parent_path(), ec);
    if (!ec && sp.available < options.min_free_bytes) {
      writer_->close();
      if (!resume) fs::remove(run_file);
      throw std::runtime_error(run_file + ": only " + std::to_string(sp.available >> 20) + " MiB free in " +
                               fs::absolute(run_file).parent_path().string() + "; a run needs room for its impact table (at least " +
                               std::to_string(options.min_free_bytes >> 20) + " MiB free)");
    }
  }
  if (!resume) fs::remove(checkpoint_path_);  // a checkpoint of an earlier run into this file is stale
}

Session::~Session() = default;

std::size_t Session::frames_written() const { return writer_->frames_written(); }

RunOutcome Session::run(RunOptions opts) {
  opts.checkpoint_path = checkpoint_path_;
  opts.resume = resume_;
  if (resume_) opts.frames_every_s = resume_->frames_every_s;
  RunOutcome out = run_engine(engine_, scene_, opts, writer_.get());
  if (writer_->frames_written() > 0) {
    // ParaView reads the frames through an XDMF file next to the HDF5 file.
    const fs::path h5(run_file_);
    xdmf_path_ = (h5.parent_path() / h5.stem()).string() + ".xmf";
    write_xdmf(xdmf_path_, h5.filename().string(), writer_->frame_times(), writer_->frame_balls(), writer_->vial_mesh_points(),
               writer_->vial_mesh_triangles());
  }
  writer_->close();
  if (!out.interrupted) fs::remove(checkpoint_path_);  // the run is complete: nothing is left to resume
  return out;
}

}  // namespace millsim
