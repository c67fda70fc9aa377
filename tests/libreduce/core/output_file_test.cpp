#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/stat.h>
#include <thread>

#include <libreduce/core/output_file.h>
#include <libreduce/core/error.h>

#include "test_util.h"

using namespace bsdf;

TEST_CASE("atomic_file: writes leave no partial file and respect the umask") {
    std::string t = (std::filesystem::temp_directory_path() / "atomic-XXXXXX").string();
    REQUIRE(mkdtemp(t.data()));
    const std::filesystem::path dir = t;
    const std::string p = (dir / "out.rad").string();
    write_output_file(p, "abc\n");
    CHECK(testing::slurp(p) == "abc\n");
    write_output_file(p, "replaced\n");
    CHECK(testing::slurp(p) == "replaced\n");
    const mode_t mask = ::umask(0);
    ::umask(mask);
    struct stat st {};
    REQUIRE(::stat(p.c_str(), &st) == 0);
    CHECK((st.st_mode & 0777) == (0666 & ~mask));
    CHECK_THROWS_AS(write_output_file((dir / "missing" / "x.rad").string(), "x"), InputError);
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
    CHECK(n == 1);  // no temporary left behind
    std::filesystem::remove_all(dir);
}

TEST_CASE("output_file: a symlink is followed and stays; a replaced file keeps its mode") {
    std::string t = (std::filesystem::temp_directory_path() / "outfile-XXXXXX").string();
    REQUIRE(mkdtemp(t.data()));
    const std::filesystem::path dir = t;
    std::filesystem::create_directory(dir / "sub");
    // A chain of two links, the second relative to its own directory, dangling.
    std::filesystem::create_symlink("real.txt", dir / "sub" / "inner");
    std::filesystem::create_symlink(dir / "sub" / "inner", dir / "outer");
    write_output_file((dir / "outer").string(), "one\n");
    CHECK(std::filesystem::is_symlink(dir / "outer"));
    CHECK(std::filesystem::is_symlink(dir / "sub" / "inner"));
    CHECK(testing::slurp((dir / "sub" / "real.txt").string()) == "one\n");
    ::chmod((dir / "sub" / "real.txt").c_str(), 0600);
    write_output_file((dir / "outer").string(), "two\n");
    CHECK(testing::slurp((dir / "sub" / "real.txt").string()) == "two\n");
    struct stat st {};
    REQUIRE(::stat((dir / "sub" / "real.txt").c_str(), &st) == 0);
    CHECK((st.st_mode & 0777) == 0600);
    // A loop of links is refused, not followed forever.
    std::filesystem::create_symlink("b", dir / "a");
    std::filesystem::create_symlink("a", dir / "b");
    CHECK_THROWS_WITH(write_output_file((dir / "a").string(), "x"),
                      doctest::Contains("too many levels of symbolic links"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("output_file: directories are refused with one line, before and at writing") {
    std::string t = (std::filesystem::temp_directory_path() / "outfile-XXXXXX").string();
    REQUIRE(mkdtemp(t.data()));
    const std::filesystem::path dir = t;
    const std::string d = dir.string();
    CHECK_THROWS_WITH(write_output_file(d, "x"), (d + ": cannot write: it is a directory").c_str());
    CHECK_THROWS_WITH(check_output_path(d), (d + ": cannot write: it is a directory").c_str());
    CHECK_THROWS_WITH(write_output_file(d + "/", "x"), (d + "/: cannot write: it is a directory").c_str());
    const std::string m = d + "/missing/x.xml";
    CHECK_THROWS_WITH(check_output_path(m), (m + ": cannot write: directory '" + d + "/missing' does not exist").c_str());
    write_output_file((dir / "plain").string(), "p");
    const std::string n = d + "/plain/x.xml";
    CHECK_THROWS_WITH(write_output_file(n, "x"), (n + ": cannot write: '" + d + "/plain' is not a directory").c_str());
    check_output_path(d + "/new.xml");  // a new file in a writable directory
    CHECK(!std::filesystem::exists(dir / "new.xml"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("output_file: a FIFO is streamed to its reader and stays a FIFO") {
    std::string t = (std::filesystem::temp_directory_path() / "outfile-XXXXXX").string();
    REQUIRE(mkdtemp(t.data()));
    const std::filesystem::path dir = t;
    const std::string fifo = (dir / "pipe").string();
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    std::string got;
    std::thread reader([&] { got = testing::slurp(fifo); });
    const std::string text(200000, 'x');  // more than a pipe's buffer
    write_output_file(fifo, text);
    reader.join();
    CHECK(got == text);
    struct stat st {};
    REQUIRE(::lstat(fifo.c_str(), &st) == 0);
    CHECK(S_ISFIFO(st.st_mode));
    std::filesystem::remove_all(dir);
}
