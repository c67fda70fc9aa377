// Checkpoints of a genbsdf run (checkpoint.h).
#include <libgen/generate/checkpoint.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include <libgen/scene/scene.h>
#include <libreduce/core/output_file.h>
#include <libreduce/core/error.h>

namespace bsdf {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'F', 'B', 'S', 'D', 'F', 'C', 'K', '2'};
constexpr std::size_t kHeader = 8 + 4 * 4;        // magic, run, cell, bins, arrays
constexpr std::size_t kTrailer = 10 * 8 + 8 + 8 + 8;  // account, errors, replicates, moments; photons, rays, checksum

const char* run_name(RunSide s) { return s == RunSide::backward ? "backward" : "forward"; }

// The arrays of a run that hold data, in a fixed order (Run: RunTally or const RunTally).
template <class Run>
auto arrays_of(Run& r) {
    std::vector<decltype(&r.trans)> a;
    for (auto* v : {&r.trans, &r.refl, &r.trans_x, &r.trans_z, &r.refl_x, &r.refl_z, &r.trans_var, &r.refl_var})
        if (!v->empty()) a.push_back(v);
    return a;
}

template <class T>
void put(std::vector<char>& out, T v) {
    const char* p = reinterpret_cast<const char*>(&v);
    out.insert(out.end(), p, p + sizeof v);
}
template <class T>
T get(const char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

std::string hex(std::uint64_t v) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", (unsigned long long)v);
    return b;
}

std::string read_all(const fs::path& p, bool& ok) {
    std::ifstream f(p, std::ios::binary);
    ok = bool(f);
    return ok ? std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>()) : std::string();
}

// The value of "key: value" in the manifest (empty when absent).
std::string field(const std::string& text, const std::string& key) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (line.compare(0, key.size() + 2, key + ": ") == 0) return line.substr(key.size() + 2);
    return {};
}

}  // namespace

std::uint64_t fnv1a(const void* data, std::size_t size, std::uint64_t h) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

std::uint64_t scene_fingerprint(const Scene& s, std::uint64_t h) {
    auto num = [&](double v) { h = fnv1a(&v, sizeof v, h); };
    auto u32 = [&](std::uint32_t v) { h = fnv1a(&v, sizeof v, h); };
    num(s.meters_per_unit);
    u32(std::uint32_t(s.vertices.size()));
    for (const Vec3& v : s.vertices) { num(v.x); num(v.y); num(v.z); }
    u32(std::uint32_t(s.triangles.size()));
    for (const Triangle& t : s.triangles) {
        for (std::uint32_t v : t.v) u32(v);
        u32(t.material[0]);
        u32(t.material[1]);
    }
    u32(std::uint32_t(s.materials.size()));
    for (const Material& m : s.materials) {
        u32(std::uint32_t(m.type()));
        h = fnv1a(m.name().data(), m.name().size(), h);
        const Rgb c = m.colour();
        num(c.r); num(c.g); num(c.b);
        for (int i = 0; i < 4; ++i) num(m.param(i));
        if (const BsdfLayer* l = m.layer()) {
            // A BSDF file on a surface: its placement, its extra parts, and the
            // file's bytes (a changed file refuses the checkpoint).
            const BsdfLayerParams& p = l->params();
            num(p.thickness); num(p.up.x); num(p.up.y); num(p.up.z);
            for (Rgb e : {p.front_r, p.back_r, p.trans}) { num(e.r); num(e.g); num(e.b); }
            u32(p.aperture ? 1 : 0);
            std::ifstream in(p.path, std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            h = fnv1a(bytes.data(), bytes.size(), h);
        }
    }
    return h;
}

std::string CheckpointKey::default_format() {
    // Cell files hold raw floats, doubles and integers: their byte order and
    // sizes are part of the format.
    return std::string("fastbsdf-checkpoint 1, ") + (std::endian::native == std::endian::little ? "little" : "big") +
           "-endian, float " + std::to_string(sizeof(float)) + ", double " + std::to_string(sizeof(double)) +
           ", tallies " + std::to_string(sizeof(CellTally));
}

Checkpoint::Checkpoint(fs::path dir, CheckpointKey key, const GenerateConfig& config)
    : dir_(std::move(dir)), key_(std::move(key)) {
    if (config.backward) runs_.push_back(RunSide::backward);
    if (config.forward) runs_.push_back(RunSide::forward);
    const IncidentBasis basis = make_basis(config);
    n_in_ = basis.incident_count();
    n_out_ = basis.exiting_count();
    arrays_ = tally_arrays(config);
    saved_.assign(runs_.size(), {});
    const std::string where = "checkpoint " + dir_.string();

    std::error_code ec;
    const fs::file_status st = fs::status(dir_, ec);
    const bool exists = fs::exists(st);
    if (exists && !fs::is_directory(st)) throw InputError(where + ": exists and is not a directory");
    const fs::path manifest = dir_ / "manifest";
    if (!exists || fs::is_empty(dir_, ec)) {
        fs::create_directories(dir_, ec);
        if (ec) throw InputError(where + ": cannot create: " + ec.message());
        for (RunSide r : runs_) {
            fs::create_directories(dir_ / run_name(r), ec);
            if (ec) throw InputError(where + ": cannot create: " + ec.message());
        }
        write_output_file(manifest.string(), manifest_text());
        return;
    }
    bool ok = false;
    const std::string text = read_all(manifest, ok);
    if (!ok) throw InputError(where + ": not a genbsdf checkpoint (no manifest, and the folder is not empty)");
    // The last line is the checksum of everything before it.
    const std::size_t cut = text.rfind("checksum: ");
    if (cut == std::string::npos || text.substr(cut) != "checksum: " + hex(fnv1a(text.data(), cut)) + "\n")
        throw InputError(where + "/manifest: damaged (checksum mismatch)");
    const std::string want = manifest_text();
    const std::string fmt = field(text, "format");
    if (fmt != key_.format)
        throw InputError(where + ": written by another build format ('" + fmt + "'; this build writes '" +
                         key_.format + "')");
    if (field(text, "command") != key_.command)
        throw InputError(where + ": made by another command ('" + field(text, "command") + "'; this run is '" +
                         key_.command + "')");
    if (field(text, "geometry") != hex(key_.geometry))
        throw InputError(where + ": made from other geometry or materials (fingerprint " +
                         field(text, "geometry") + ", this run's " + hex(key_.geometry) + ")");
    if (text != want)  // same command and scene, other layout: a build that counts differently
        throw InputError(where + ": its tally layout ('" + field(text, "layout") + "') is not this run's ('" +
                         field(want, "layout") + "')");

    // Every saved cell is read and checked now, so that a damaged one stops the
    // run before any tracing.
    for (std::size_t r = 0; r < runs_.size(); ++r) {
        const fs::path sub = dir_ / run_name(runs_[r]);
        saved_[r].assign(std::size_t(n_in_), 0);
        if (!fs::is_directory(sub, ec)) throw InputError(where + ": " + run_name(runs_[r]) + " folder is missing");
        for (const fs::directory_entry& e : fs::directory_iterator(sub, ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind(".", 0) == 0) {  // a temporary file of a write the kill interrupted
                fs::remove(e.path(), ec);
                continue;
            }
            int cell = -1;
            char extra = 0;
            if (std::sscanf(name.c_str(), "cell-%d%c", &cell, &extra) != 1 || cell < 0 || cell >= n_in_ ||
                cell_path(runs_[r], cell).filename() != name)
                throw InputError(where + ": unexpected file " + e.path().string());
            (void)read_cell(runs_[r], cell, e.path());
            saved_[r][std::size_t(cell)] = 1;
            ++resumed_;
        }
        if (ec) throw InputError(where + ": cannot read: " + ec.message());
    }
}

std::string Checkpoint::manifest_text() const {
    std::string runs;
    for (RunSide r : runs_) runs += std::string(runs.empty() ? "" : "+") + run_name(r);
    std::string t = "genbsdf checkpoint\n";
    t += "format: " + key_.format + "\n";
    t += "command: " + key_.command + "\n";
    t += "geometry: " + hex(key_.geometry) + "\n";
    t += "layout: " + runs + ", " + std::to_string(n_in_) + " incident cells, " + std::to_string(n_out_) +
         " bins, " + std::to_string(arrays_) + " arrays\n";
    return t + "checksum: " + hex(fnv1a(t.data(), t.size())) + "\n";
}

fs::path Checkpoint::cell_path(RunSide side, int cell) const {
    char name[32];
    std::snprintf(name, sizeof name, "cell-%06d", cell);
    return dir_ / run_name(side) / name;
}

std::size_t Checkpoint::cell_bytes() const {
    return kHeader + std::size_t(arrays_) * std::size_t(n_out_) * sizeof(float) + kTrailer;
}

std::vector<char> Checkpoint::read_cell(RunSide side, int cell, const fs::path& p) const {
    const std::string where = "checkpoint " + p.string();
    std::ifstream f(p, std::ios::binary);
    if (!f) throw InputError(where + ": cannot read: " + std::strerror(errno));
    std::vector<char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const std::size_t want = cell_bytes();
    if (b.size() < want)
        throw InputError(where + ": truncated (" + std::to_string(b.size()) + " of " + std::to_string(want) +
                         " bytes)");
    if (b.size() > want)
        throw InputError(where + ": damaged (" + std::to_string(b.size()) + " bytes, expected " +
                         std::to_string(want) + ")");
    if (get<std::uint64_t>(b.data() + want - 8) != fnv1a(b.data(), want - 8))
        throw InputError(where + ": damaged (checksum mismatch)");
    if (std::memcmp(b.data(), kMagic, 8) != 0 || get<std::uint32_t>(b.data() + 8) != std::uint32_t(side) ||
        get<std::uint32_t>(b.data() + 12) != std::uint32_t(cell) ||
        get<std::uint32_t>(b.data() + 16) != std::uint32_t(n_out_) ||
        get<std::uint32_t>(b.data() + 20) != std::uint32_t(arrays_))
        throw InputError(where + ": damaged (its header names another cell or layout)");
    return b;
}

bool Checkpoint::restore(RunSide side, int cell, RunTally& run, std::uint64_t& rays) {
    const std::size_t r = std::size_t(std::find(runs_.begin(), runs_.end(), side) - runs_.begin());
    if (r >= runs_.size() || cell < 0 || cell >= n_in_ || saved_[r].empty() || !saved_[r][std::size_t(cell)])
        return false;
    const std::vector<char> b = read_cell(side, cell, cell_path(side, cell));
    const char* p = b.data() + kHeader;
    const auto arrays = arrays_of(run);
    if (int(arrays.size()) != arrays_) throw UsageError("checkpoint: the run's arrays are not the checkpoint's");
    for (std::vector<float>* a : arrays) {
        std::memcpy(a->data() + run.index(cell, 0), p, std::size_t(n_out_) * sizeof(float));
        p += std::size_t(n_out_) * sizeof(float);
    }
    CellTally& c = run.cells[std::size_t(cell)];
    c.account.transmitted = get<double>(p);
    c.account.reflected = get<double>(p + 8);
    c.account.absorbed = get<double>(p + 16);
    c.account.lost = get<double>(p + 24);
    c.transmitted_error = get<double>(p + 32);
    c.reflected_error = get<double>(p + 40);
    c.dh_t_rep = get<double>(p + 48);
    c.dh_r_rep = get<double>(p + 56);
    c.t2 = get<double>(p + 64);
    c.r2 = get<double>(p + 72);
    c.photons = get<std::uint64_t>(p + 80);
    rays = get<std::uint64_t>(p + 88);
    return true;
}

void Checkpoint::save(RunSide side, int cell, const RunTally& run, std::uint64_t rays) {
    std::vector<char> b;
    b.reserve(cell_bytes());
    b.insert(b.end(), kMagic, kMagic + 8);
    put(b, std::uint32_t(side));
    put(b, std::uint32_t(cell));
    put(b, std::uint32_t(n_out_));
    put(b, std::uint32_t(arrays_));
    for (const std::vector<float>* a : arrays_of(run)) {
        const char* p = reinterpret_cast<const char*>(a->data() + run.index(cell, 0));
        b.insert(b.end(), p, p + std::size_t(n_out_) * sizeof(float));
    }
    const CellTally& c = run.cells[std::size_t(cell)];
    for (double v : {c.account.transmitted, c.account.reflected, c.account.absorbed, c.account.lost,
                     c.transmitted_error, c.reflected_error, c.dh_t_rep,
                     c.dh_r_rep, c.t2, c.r2})
        put(b, v);
    put(b, c.photons);
    put(b, rays);
    put(b, fnv1a(b.data(), b.size()));
    write_output_file(cell_path(side, cell).string(), std::string_view(b.data(), b.size()));
}

}  // namespace bsdf
