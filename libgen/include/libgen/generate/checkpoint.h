// Checkpoints of a genbsdf run (genbsdf --checkpoint DIR): every finished incident
// cell is saved as it completes, so that a killed run, rerun with the same command
// and DIR, traces only the cells still missing. A cell's result depends on the
// seed, the run and the cell only (generator.h), so the resumed output is
// byte-identical to an uninterrupted run.
//
// DIR holds `manifest` (text: the checkpoint format, the build's number layout,
// the command, the geometry fingerprint and the tally layout, with a checksum)
// and one file per finished cell, `backward/cell-NNNNNN` or `forward/...`: a
// binary header (magic, run, cell, bins, arrays), the cell's float arrays, its
// energy account and ray count, and an FNV-1a 64 checksum of all of it. Every
// file is written through a temporary file and renamed (output_file.h), so a kill
// loses at most the cells in flight (one per thread) and never leaves a torn file
// under a cell's name. Opening refuses, with an InputError naming DIR and the
// reason, a path that is not a directory, a folder that is not a checkpoint, a
// damaged manifest, another format, another command, other geometry, and any
// truncated or damaged cell file: a checkpoint is never silently reused or
// partly reused. The caller removes DIR once its output is written (genbsdf
// keeps one DIR for all its bands).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <libgen/generate/generator.h>

namespace bsdf {

class Scene;

// What must match for a checkpoint to be resumed.
struct CheckpointKey {
    // The file layout and the number formats of this build; a checkpoint made by
    // a build that differs is refused ("another build format").
    std::string format = default_format();
    std::string command;       // the options that decide the output (genbsdf: its arguments less -n, -o, ...)
    std::uint64_t geometry = 0;  // scene_fingerprint() of the traced scene (and whatever else the caller adds)
    static std::string default_format();
};

// FNV-1a 64 of the scene as traced: vertices, triangles and their materials
// (type, name, colour, parameters), and the unit.
std::uint64_t scene_fingerprint(const Scene& scene, std::uint64_t start = 14695981039346656037ull);
// FNV-1a 64 of bytes, continuing from `h`.
std::uint64_t fnv1a(const void* data, std::size_t size, std::uint64_t h = 14695981039346656037ull);

class Checkpoint final : public CellStore {
public:
    // Opens DIR for this run: creates it (and its manifest) when it is missing or
    // an empty folder; otherwise checks the manifest and every saved cell. The
    // tally layout (cells, bins, arrays per run) comes from the configuration.
    Checkpoint(std::filesystem::path dir, CheckpointKey key, const GenerateConfig& config);

    bool restore(RunSide side, int cell, RunTally& run, std::uint64_t& rays) override;
    void save(RunSide side, int cell, const RunTally& run, std::uint64_t rays) override;

    // Cells found saved when opened (all runs), and all cells of this run.
    std::size_t resumed() const { return resumed_; }
    std::size_t total_cells() const { return std::size_t(n_in_) * runs_.size(); }
    const std::filesystem::path& dir() const { return dir_; }

private:
    std::filesystem::path cell_path(RunSide side, int cell) const;
    // The bytes of a cell file, checked; throws InputError naming the file.
    std::vector<char> read_cell(RunSide side, int cell, const std::filesystem::path& p) const;
    std::string manifest_text() const;
    std::size_t cell_bytes() const;

    std::filesystem::path dir_;
    CheckpointKey key_;
    std::vector<RunSide> runs_;
    int n_in_ = 0, n_out_ = 0, arrays_ = 0;
    std::vector<std::vector<char>> saved_;  // [run][cell]: found when opened
    std::size_t resumed_ = 0;
};

}  // namespace bsdf
