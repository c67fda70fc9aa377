// Complete-or-absent output files (atomic_file.h).
#include <libreduce/core/atomic_file.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

#include <libreduce/core/error.h>

namespace bsdf {

void write_file_atomic(const std::string& path, std::string_view text) {
    const std::filesystem::path target(path);
    const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
    std::string tmpl = (dir / ("." + target.filename().string() + ".XXXXXX")).string();
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) throw InputError(FileLoc{path, 0}, std::string("cannot write: ") + std::strerror(errno));
    std::size_t done = 0;
    bool ok = true;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            ok = false;
            break;
        }
        done += std::size_t(n);
    }
    const int saved = errno;
    // The process umask, read once: umask() can only be read by setting it, which
    // would race with a write on another thread (checkpoint cells are written
    // from worker threads).
    static const mode_t mask = [] {
        const mode_t m = ::umask(0);
        ::umask(m);
        return m;
    }();
    ::fchmod(fd, 0666 & ~mask);
    if (::close(fd) != 0) ok = false;
    if (!ok || std::rename(tmpl.c_str(), path.c_str()) != 0) {
        const int e = ok ? errno : saved;
        ::unlink(tmpl.c_str());
        throw InputError(FileLoc{path, 0}, std::string("cannot write: ") + std::strerror(e));
    }
}

}  // namespace bsdf
