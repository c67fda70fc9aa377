#include <libgen/io/mesh_reader.h>

// The IO header must come before the mesh types so that the readers register.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <algorithm>
#include <cctype>
#include <sstream>

#include <libgen/scene/polygon.h>

namespace bsdf {

namespace {

using Mesh = OpenMesh::PolyMesh_ArrayKernelT<OpenMesh::DefaultTraitsDouble>;

std::string lower_ext(const std::filesystem::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return e;
}

// Routes OpenMesh's error stream into a string while it lives.
class CaptureOmErr {
public:
    CaptureOmErr() {
        ::omerr().disconnect(std::cerr);
        ::omerr().connect(buf_);
    }
    ~CaptureOmErr() {
        ::omerr().flush();
        ::omerr().disconnect(buf_);
        ::omerr().connect(std::cerr);
    }
    std::string text() {
        ::omerr().flush();
        return buf_.str();
    }

private:
    std::ostringstream buf_;
};

}  // namespace

bool is_openmesh_format(const std::filesystem::path& file) {
    const std::string e = lower_ext(file);
    return e == ".ply" || e == ".off" || e == ".stl" || e == ".om";
}

Scene read_mesh(const std::filesystem::path& file, const ReadOptions& options) {
    const FileLoc loc{file.string(), 0};
    if (!std::filesystem::exists(file)) throw InputError(loc, "cannot open '" + file.string() + "'");
    Mesh mesh;
    std::string messages;
    bool ok = false;
    {
        CaptureOmErr capture;
        OpenMesh::IO::Options opt;
        ok = OpenMesh::IO::read_mesh(mesh, file.string(), opt);
        messages = capture.text();
    }
    if (!ok) throw InputError(loc, "OpenMesh could not read the mesh" + (messages.empty() ? "" : ": " + messages));
    // Count and summarise what OpenMesh rejected.
    std::size_t complex = 0;
    for (std::size_t p = 0; (p = messages.find("complex", p)) != std::string::npos; ++p) ++complex;
    if (complex > 0)
        options.warning(loc.str() + ": OpenMesh reported " + std::to_string(complex) +
                        " non-manifold face(s) and re-added them with duplicated vertices");
    else if (!messages.empty())
        options.warning(loc.str() + ": OpenMesh: " + messages.substr(0, 300));

    Scene scene;
    scene.meters_per_unit = options.obj_unit;
    MgfMaterial grey;
    grey.rd = 0.5;
    const std::uint32_t mat = scene.add_material(Material::from_mgf("mesh_default", grey));
    const std::uint32_t obj = scene.object_index(file.stem().string());
    for (const auto vh : mesh.vertices()) {
        const auto p = mesh.point(vh);
        scene.add_vertex({p[0], p[1], p[2]});
    }
    std::vector<std::uint32_t> loop;
    std::size_t degenerate = 0;
    for (const auto fh : mesh.faces()) {
        loop.clear();
        for (const auto vh : mesh.fv_range(fh)) loop.push_back(std::uint32_t(vh.idx()));
        check_face_limit(scene, options, loc);
        if (!scene.add_face(loop, mat, mat, obj)) ++degenerate;
    }
    if (degenerate > 0) options.warning(loc.str() + ": " + std::to_string(degenerate) + " degenerate face(s) skipped");
    return scene;
}

}  // namespace bsdf
