// Radiance's search for auxiliary files (raypath.h).
#include <libgen/io/raypath.h>

#include <cstdlib>
#include <sys/stat.h>

#include <libreduce/core/error.h>

namespace bsdf {

namespace {

bool is_regular_file(const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

std::string resolve_bsdf_path(const std::string& file) {
    if (file.empty()) throw InputError("empty file name");
    if (file[0] == '/' || file[0] == '.' || file[0] == '~') {
        std::string p = file;
        if (p.size() >= 2 && p[0] == '~' && p[1] == '/') {
            const char* home = std::getenv("HOME");
            if (home) p = std::string(home) + p.substr(1);
        }
        if (!is_regular_file(p)) throw InputError(FileLoc{file, 0}, "cannot open file (no such file)");
        return p;
    }
    const char* env = std::getenv("RAYPATH");
    const std::string raypath = env ? env : ".:/usr/local/lib/ray";
    std::size_t start = 0;
    while (start <= raypath.size()) {
        std::size_t end = raypath.find(':', start);
        if (end == std::string::npos) end = raypath.size();
        std::string dir = raypath.substr(start, end - start);
        if (dir.empty()) dir = ".";
        const std::string p = dir == "." ? file : dir + "/" + file;
        if (is_regular_file(p)) return p;
        start = end + 1;
    }
    throw InputError(FileLoc{file, 0}, "cannot find file (searched RAYPATH " + raypath + ")");
}

}  // namespace bsdf
