// CSV time series: header with units, every row flushed at once, appending on reopen (restart)
// without losing a byte, refusing a different header, exact number round trip.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "test_files.h"
#include "atomic_file.h"
#include "csv_writer.h"

using namespace tiledem;
using tiledem::test::scratch;
using tiledem::test::slurp;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kColumns = {"t_s", "kinetic_energy_J", "punch_force_N"};

}  // namespace

TEST_CASE("a new CSV gets the header, rows are on disk as soon as written", "[csv]") {
  const fs::path f = scratch("csv_new") / "energy.csv";
  CsvWriter w(f.string(), kColumns);
  CHECK(slurp(f) == "t_s,kinetic_energy_J,punch_force_N\n");
  w.row({0.0, 1.5e-9, 0.0});
  // Read while the writer is still open: the row is flushed
  CHECK(slurp(f) == "t_s,kinetic_energy_J,punch_force_N\n0,1.5e-09,0\n");
  w.row({1e-4, 0.1 + 0.2, -3.25});
  CHECK(w.rows_written() == 2);
  CsvTable t = read_csv(f.string());
  CHECK(t.columns == kColumns);
  REQUIRE(t.rows.size() == 2);
  CHECK(t.rows[1][1] == 0.1 + 0.2);  // shortest round-trip text, exact
  CHECK(t.column("punch_force_N") == 2);
  CHECK_THROWS_WITH(t.column("punch_force"), Catch::Contains("did you mean 'punch_force_N'"));
  CHECK_THROWS_WITH(w.row({1.0}), Catch::Contains("a row of 1 values for 3 columns"));
}

TEST_CASE("reopening appends after what was written", "[csv]") {
  const fs::path f = scratch("csv_append") / "energy.csv";
  {
    CsvWriter w(f.string(), kColumns);
    w.row({0, 1, 2});
    w.row({1, 2, 3});
  }
  const std::string before = slurp(f);
  {
    CsvWriter w(f.string(), kColumns);  // a restarted run
    CHECK(w.rows_written() == 0);
    w.row({2, 3, 4});
  }
  const std::string after = slurp(f);
  CHECK(after.substr(0, before.size()) == before);  // not one byte lost
  CHECK(after == before + "2,3,4\n");
  CHECK(read_csv(f.string()).rows.size() == 3);
}

TEST_CASE("reopening refuses other columns and keeps the file", "[csv]") {
  const fs::path f = scratch("csv_header") / "energy.csv";
  { CsvWriter(f.string(), kColumns).row({0, 1, 2}); }
  const std::string before = slurp(f);
  CHECK_THROWS_WITH(CsvWriter(f.string(), {"t_s", "kinetic_energy_J"}),
                    Catch::Contains("has the columns 't_s,kinetic_energy_J,punch_force_N', not 't_s,kinetic_energy_J'"));
  CHECK(slurp(f) == before);
}

TEST_CASE("a row cut short by a crash is kept, the next row starts on a new line", "[csv]") {
  const fs::path f = scratch("csv_cut") / "energy.csv";
  write_file_atomic(f.string(), "t_s,kinetic_energy_J,punch_force_N\n0,1,2\n1,2");
  {
    CsvWriter w(f.string(), kColumns);
    w.row({2, 3, 4});
  }
  CHECK(slurp(f) == "t_s,kinetic_energy_J,punch_force_N\n0,1,2\n1,2\n2,3,4\n");
  CsvTable t = read_csv(f.string());
  REQUIRE(t.rows.size() == 2);
  CHECK(t.rows[1] == std::vector<double>{2, 3, 4});
  CHECK(t.skipped_lines == std::vector<std::size_t>{3});
}

TEST_CASE("an empty existing file gets the header", "[csv]") {
  const fs::path f = scratch("csv_empty") / "e.csv";
  write_file_atomic(f.string(), "");
  CsvWriter w(f.string(), {"t_s"});
  w.row({0.5});
  CHECK(slurp(f) == "t_s\n0.5\n");
}

TEST_CASE("special values and bad column names", "[csv]") {
  CHECK(csv_number(std::numeric_limits<double>::quiet_NaN()) == "nan");
  CHECK(csv_number(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(csv_number(1e300) == "1e+300");
  CHECK(csv_number(-0.125) == "-0.125");
  const fs::path d = scratch("csv_bad");
  CHECK_THROWS_WITH(CsvWriter((d / "a.csv").string(), {"t_s", "a,b"}), Catch::Contains("bad column name 'a,b'"));
  CHECK_THROWS_WITH(CsvWriter((d / "a.csv").string(), {"t_s", "t_s"}), Catch::Contains("column 't_s' given twice"));
  CHECK_THROWS_WITH(CsvWriter((d / "a.csv").string(), {}), Catch::Contains("no columns"));
  CHECK_THROWS_AS(CsvWriter("/nonexistent-folder/a.csv", {"t_s"}), OutputError);
  CsvWriter w((d / "b.csv").string(), {"t_s", "x_m"});
  w.row({1, std::numeric_limits<double>::quiet_NaN()});
  CsvTable t = read_csv((d / "b.csv").string());
  REQUIRE(t.rows.size() == 1);
  CHECK(std::isnan(t.rows[0][1]));
}
