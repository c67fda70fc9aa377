#include <libgen/io/scene_input.h>

#include <libgen/io/mesh_reader.h>
#include <libgen/io/mgf_reader.h>
#include <libgen/io/obj_reader.h>
#include <libgen/io/radiance_reader.h>

#include <algorithm>
#include <cctype>

namespace bsdf {

SceneFormat format_of(const std::filesystem::path& file, bool mgf_by_default) {
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".mgf") return SceneFormat::mgf;
    if (ext == ".obj") return SceneFormat::obj;
    if (is_openmesh_format(file)) return SceneFormat::mesh;
    return mgf_by_default ? SceneFormat::mgf : SceneFormat::radiance;
}

Scene load_scene(const std::filesystem::path& file, const ReadOptions& options) {
    switch (format_of(file, options.mgf_by_default)) {
    case SceneFormat::mgf: return read_mgf(file, options);
    case SceneFormat::obj: return read_obj(file, options);
    case SceneFormat::mesh: return read_mesh(file, options);
    case SceneFormat::radiance: break;
    }
    return read_radiance(file, options);
}

Scene load_scene(const std::vector<std::filesystem::path>& files, const ReadOptions& options) {
    if (files.empty()) throw InputError("no scene files given");
    // Consecutive Radiance files are read as one stream so that modifiers carry over.
    std::vector<Scene> parts;
    for (std::size_t i = 0; i < files.size();) {
        auto radiance = [&](std::size_t k) { return format_of(files[k], options.mgf_by_default) == SceneFormat::radiance; };
        if (radiance(i)) {
            std::size_t j = i;
            while (j < files.size() && radiance(j)) ++j;
            parts.push_back(read_radiance(std::vector<std::filesystem::path>(files.begin() + long(i), files.begin() + long(j)), options));
            i = j;
        } else {
            parts.push_back(load_scene(files[i], options));
            ++i;
        }
    }
    Scene scene = std::move(parts[0]);
    for (std::size_t i = 1; i < parts.size(); ++i) {
        Scene& s = parts[i];
        if (s.meters_per_unit != scene.meters_per_unit) {  // bring it to the first file's unit
            const double f = s.meters_per_unit / scene.meters_per_unit;
            for (Vec3& v : s.vertices) v = v * f;
        }
        scene.append(s);
    }
    return scene;
}

void check_face_limit(const Scene& scene, const ReadOptions& options, const FileLoc& loc, const char* hint) {
    if (scene.faces.size() >= options.max_faces)
        throw InputError(loc, "more than " + std::to_string(options.max_faces) + " faces: the scene is too large" +
                                  (hint ? std::string(" (") + hint + ")" : std::string()));
}

}  // namespace bsdf
