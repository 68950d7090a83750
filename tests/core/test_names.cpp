// The one "did you mean" of pamctl's messages (names.hpp).
#include <gtest/gtest.h>

#include <pamctl/names.hpp>

namespace pamctl {
namespace {

TEST(Names, EditDistanceCountsInsertionsDeletionsSubstitutionsAndSwaps) {
  EXPECT_EQ(edit_distance("", ""), 0u);
  EXPECT_EQ(edit_distance("lr", ""), 2u);
  EXPECT_EQ(edit_distance("", "lr"), 2u);
  EXPECT_EQ(edit_distance("--lrr", "--lr"), 1u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("fibre", "fiber"), 1u);  // two neighbours swapped: one slip
  EXPECT_EQ(edit_distance("pid", "mpc"), 3u);
}

TEST(Names, NearestNameSuggestsOnlyLikelyTypos) {
  const std::vector<std::string> refs = {"step", "triangle", "sine", "random", "smooth-random"};
  EXPECT_EQ(nearest_name("stepp", refs), "step");
  EXPECT_EQ(nearest_name("triangel", refs), "triangle");
  EXPECT_EQ(nearest_name("Sine", refs), "sine");             // case does not count
  EXPECT_EQ(nearest_name("smooth", refs), "smooth-random");  // cut short
  EXPECT_EQ(nearest_name("sin", refs), "sine");
  EXPECT_EQ(nearest_name("chirp", refs), "");  // nothing near
  EXPECT_EQ(nearest_name("step", refs), "");   // a valid name needs no suggestion
  EXPECT_EQ(nearest_name("", refs), "");
  EXPECT_EQ(nearest_name("pdi", {"pid", "mpc"}), "pid");
  EXPECT_EQ(nearest_name("lqr", {"pid", "mpc"}), "");
  EXPECT_EQ(nearest_name("fibre", {"time_s", "pressure_kpa", "fiber"}), "fiber");
  // A long name that merely starts with the word is no typo of it.
  EXPECT_EQ(nearest_name("time_s", {"time_s;pressure_kpa;fiber;length_mm"}), "");
}

TEST(Names, DidYouMeanAndJoinNames) {
  EXPECT_EQ(did_you_mean("jsno", {"text", "json"}), " (did you mean 'json'?)");
  EXPECT_EQ(did_you_mean("--lrr", {"--lr", "--log"}, ""), " (did you mean --lr?)");
  EXPECT_EQ(did_you_mean("yaml", {"text", "json"}), "");
  EXPECT_EQ(join_names({"pid"}), "pid");
  EXPECT_EQ(join_names({"pid", "mpc"}), "pid or mpc");
  EXPECT_EQ(join_names({"pid", "mpc", "constant"}), "pid, mpc or constant");
  EXPECT_EQ(join_names({"a", "b", "c"}, ", "), "a, b, c");
}

}  // namespace
}  // namespace pamctl
