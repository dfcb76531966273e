// The parameter table helper on a config of its own: validation, setting by name, the list.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../support/param_table_checks.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/core/param_table.hpp"

namespace fovea {
namespace {

struct Toy {
  double gain = 0.5;
  int rows = 3;
  bool on = true;
  static ParamTable<Toy> params() {
    static const Param<Toy> table[] = {
        real("gain", &Toy::gain, above(0, 1), "how much"),
        integer("rows", &Toy::rows, closed(1, 8), "how many rows"),
        flag("on", &Toy::on, "whether"),
    };
    return table;
  }
  void validate() const { validate_all(params(), *this, "toy."); }
};

TEST(ParamTable, ValidatesEachRowNamingTheField) {
  Toy t;
  EXPECT_NO_THROW(t.validate());
  t.gain = 0.0;  // the open end
  try {
    t.validate();
    FAIL() << "accepted gain 0";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "toy.gain");
    EXPECT_NE(std::string(e.what()).find("(0, 1]"), std::string::npos) << e.what();
  }
  t.gain = 1.0;
  t.rows = 9;
  EXPECT_EQ(test::refused_field(t), "toy.rows");
}

TEST(ParamTable, SetsByNameOrSaysWhyNot) {
  Toy t;
  EXPECT_EQ(set_by_name(Toy::params(), t, "gain", 0.25), "");
  EXPECT_EQ(t.gain, 0.25);
  EXPECT_EQ(set_by_name(Toy::params(), t, "rows", 8.0), "");
  EXPECT_EQ(t.rows, 8);
  EXPECT_EQ(set_by_name(Toy::params(), t, "on", 0.0), "");
  EXPECT_FALSE(t.on);
  EXPECT_EQ(set_by_name(Toy::params(), t, "on", 2.0), "must be 0 or 1");
  EXPECT_EQ(set_by_name(Toy::params(), t, "rows", 2.5), "must be an integer");
  EXPECT_EQ(set_by_name(Toy::params(), t, "gain", std::nan("")), "is not finite");
  EXPECT_EQ(set_by_name(Toy::params(), t, "gain", 2.0), "= 2 is outside the allowed range (0, 1]");
  EXPECT_EQ(set_by_name(Toy::params(), t, "speed", 1.0), "is not a parameter");
  EXPECT_EQ(t.gain, 0.25);
  EXPECT_EQ(t.rows, 8);
}

TEST(ParamTable, ListsEveryRowWithRangeAndDefault) {
  EXPECT_EQ(param_markdown_rows(Toy::params(), "toy."),
            "| `toy.gain` | (0, 1] | 0.5 | how much |\n"
            "| `toy.rows` | [1, 8] integer | 3 | how many rows |\n"
            "| `toy.on` | 0 / 1 | 1 | whether |\n");
}

TEST(ParamTable, TheGenericChecksPassOnAWellFormedTable) {
  test::check_param_table(Toy::params(), "toy.");
}

}  // namespace
}  // namespace fovea
