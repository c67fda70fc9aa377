// The output policy of every tool (output_file.h).
#include <libreduce/core/output_file.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <libreduce/core/error.h>

namespace bsdf {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& why) {
    throw InputError(FileLoc{path, 0}, "cannot write: " + why);
}

// Where a path leads: a regular file (existing or not) to replace atomically, a
// stream to open, or one of this process's descriptors.
struct Target {
    enum Kind { file, stream, descriptor } kind = file;
    std::string path;  // file, stream: the resolved path
    std::string dir;   // file: its resolved directory
    int fd = -1;       // descriptor
    bool exists = false;
    mode_t mode = 0;   // file: the mode of the file it replaces
};

void check_open(const std::string& given, int fd) {
    if (::fcntl(fd, F_GETFL) < 0) fail(given, "descriptor " + std::to_string(fd) + " is not open");
}

// "/proc/self/fd", "/proc/thread-self/fd", "/proc/<our pid>/fd" or
// "/proc/<our pid>/task/<tid>/fd": the directory of this process's descriptors
// (realpath gives /proc/<pid>/... for the first two and for /dev/fd).
bool own_fd_dir(const std::string& dir) {
    const std::string pid = "/proc/" + std::to_string(::getpid());
    if (dir == "/proc/self/fd" || dir == "/proc/thread-self/fd" || dir == pid + "/fd") return true;
    const std::string task = pid + "/task/";
    if (dir.compare(0, task.size(), task) != 0 || dir.size() < task.size() + 4) return false;
    const std::string rest = dir.substr(task.size());
    const std::size_t slash = rest.find('/');
    if (slash == 0 || slash == std::string::npos || rest.substr(slash) != "/fd") return false;
    for (std::size_t i = 0; i < slash; ++i)
        if (rest[i] < '0' || rest[i] > '9') return false;
    return true;
}

bool all_digits(const std::string& s) {
    if (s.empty() || s.size() > 9) return false;
    for (char c : s)
        if (c < '0' || c > '9') return false;
    return true;
}

Target resolve(const std::string& given) {
    if (given.empty()) fail(given, "empty file name");
    std::string p = given;
    for (int hop = 0; hop <= 40; ++hop) {
        // Split into directory and last component; a trailing slash names a directory.
        if (p.back() == '/') {
            struct stat st {};
            if (::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) fail(given, "it is a directory");
            fail(given, "a file name cannot end in '/'");
        }
        const std::size_t slash = p.rfind('/');
        const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : p.substr(0, slash);
        const std::string name = slash == std::string::npos ? p : p.substr(slash + 1);
        char* real = ::realpath(dir.c_str(), nullptr);
        if (!real) {
            const int e = errno;
            if (e == ENOENT) fail(given, "directory '" + dir + "' does not exist");
            if (e == ENOTDIR) fail(given, "'" + dir + "' is not a directory");
            fail(given, "directory '" + dir + "': " + std::strerror(e));
        }
        const std::string rdir = real;
        std::free(real);
        struct stat dst {};
        if (::stat(rdir.c_str(), &dst) != 0 || !S_ISDIR(dst.st_mode)) fail(given, "'" + dir + "' is not a directory");
        if (name == "." || name == "..") fail(given, "it is a directory");
        if (own_fd_dir(rdir) && all_digits(name)) {
            Target t;
            t.kind = Target::descriptor;
            t.fd = std::atoi(name.c_str());
            return t;
        }
        const std::string full = (rdir == "/" ? "" : rdir) + "/" + name;
        struct stat st {};
        if (::lstat(full.c_str(), &st) != 0) {
            if (errno == ENOENT) return Target{Target::file, full, rdir, -1, false, 0};
            fail(given, std::strerror(errno));
        }
        if (S_ISLNK(st.st_mode)) {
            std::string link(PATH_MAX, '\0');
            const ssize_t n = ::readlink(full.c_str(), link.data(), link.size());
            if (n <= 0) fail(given, std::string("cannot read the link '") + full + "': " + std::strerror(errno));
            link.resize(std::size_t(n));
            p = link[0] == '/' ? link : (rdir == "/" ? "" : rdir) + "/" + link;
            continue;
        }
        if (S_ISDIR(st.st_mode)) fail(given, "it is a directory");
        if (S_ISREG(st.st_mode)) return Target{Target::file, full, rdir, -1, true, st.st_mode & 07777};
        return Target{Target::stream, full, {}, -1, true, 0};  // device, FIFO, socket
    }
    fail(given, "too many levels of symbolic links");
}

// Writes all of `text` to fd; false with errno set on failure. A reader that has
// gone away gives EPIPE instead of killing the process with SIGPIPE (the signal
// is blocked for this thread during the write and a SIGPIPE it raised is
// consumed), so the tool can say what happened and exit non-zero.
bool write_all(int fd, std::string_view text) {
    sigset_t pipe_set, old;
    sigemptyset(&pipe_set);
    sigaddset(&pipe_set, SIGPIPE);
    sigset_t pending;
    sigemptyset(&pending);
    ::sigpending(&pending);
    const bool was_pending = sigismember(&pending, SIGPIPE) == 1;
    ::pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
    std::size_t done = 0;
    bool ok = true;
    int err = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) {  // a non-blocking descriptor
                pollfd pfd{fd, POLLOUT, 0};
                ::poll(&pfd, 1, -1);
                continue;
            }
            ok = false;
            err = errno;
            break;
        }
        done += std::size_t(n);
    }
    if (!ok && err == EPIPE && !was_pending) {
        const timespec zero{0, 0};
        ::sigtimedwait(&pipe_set, nullptr, &zero);
    }
    ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
    errno = err;
    return ok;
}

// The process umask, read once: umask() can only be read by setting it, which
// would race with a write on another thread (checkpoint cells are written from
// worker threads).
mode_t process_umask() {
    static const mode_t mask = [] {
        const mode_t m = ::umask(0);
        ::umask(m);
        return m;
    }();
    return mask;
}

void write_atomic(const std::string& given, const Target& t, std::string_view text) {
    std::string tmpl = (t.dir == "/" ? "" : t.dir) + "/." + t.path.substr(t.path.rfind('/') + 1) + ".XXXXXX";
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) fail(given, std::strerror(errno));
    bool ok = write_all(fd, text);
    const int saved = errno;
    ::fchmod(fd, t.exists ? t.mode : 0666 & ~process_umask());
    if (::close(fd) != 0 && ok) ok = false;
    const int close_err = errno;
    if (!ok || std::rename(tmpl.c_str(), t.path.c_str()) != 0) {
        const int e = ok ? errno : (saved ? saved : close_err);
        ::unlink(tmpl.c_str());
        fail(given, std::strerror(e));
    }
}

void write_stream(const std::string& given, const Target& t, std::string_view text) {
    int fd = t.fd;
    if (t.kind == Target::descriptor) {
        check_open(given, fd);
        // What this process buffered for its standard streams goes first.
        std::fflush(nullptr);
    } else {
        do fd = ::open(t.path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
        while (fd < 0 && errno == EINTR);
        if (fd < 0) fail(given, std::strerror(errno));
    }
    const bool ok = write_all(fd, text);
    const int e = errno;
    if (t.kind != Target::descriptor && ::close(fd) != 0 && ok) fail(given, std::strerror(errno));
    if (!ok) fail(given, std::string(std::strerror(e)) + " (a stream: what was written before the failure stays)");
}

}  // namespace

void write_output_file(const std::string& path, std::string_view text) {
    const Target t = resolve(path);
    if (t.kind == Target::file) write_atomic(path, t, text);
    else write_stream(path, t, text);
}

void check_output_path(const std::string& path) {
    const Target t = resolve(path);
    if (t.kind == Target::descriptor) {
        check_open(path, t.fd);
        return;
    }
    if (t.kind == Target::stream) return;
    if (::access(t.dir.c_str(), W_OK | X_OK) != 0)
        fail(path, "directory '" + t.dir + "': " + std::strerror(errno));
}

}  // namespace bsdf
