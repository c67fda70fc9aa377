#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/stat.h>

#include <libreduce/core/atomic_file.h>
#include <libreduce/core/error.h>

#include "test_util.h"

using namespace bsdf;

TEST_CASE("atomic_file: writes leave no partial file and respect the umask") {
    std::string t = (std::filesystem::temp_directory_path() / "atomic-XXXXXX").string();
    REQUIRE(mkdtemp(t.data()));
    const std::filesystem::path dir = t;
    const std::string p = (dir / "out.rad").string();
    write_file_atomic(p, "abc\n");
    CHECK(testing::slurp(p) == "abc\n");
    write_file_atomic(p, "replaced\n");
    CHECK(testing::slurp(p) == "replaced\n");
    const mode_t mask = ::umask(0);
    ::umask(mask);
    struct stat st {};
    REQUIRE(::stat(p.c_str(), &st) == 0);
    CHECK((st.st_mode & 0777) == (0666 & ~mask));
    CHECK_THROWS_AS(write_file_atomic((dir / "missing" / "x.rad").string(), "x"), InputError);
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
    CHECK(n == 1);  // no temporary left behind
    std::filesystem::remove_all(dir);
}
