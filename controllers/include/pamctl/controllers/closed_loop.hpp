#pragma once
/// @file
/// The old path of <pamctl/loop/closed_loop.hpp>: ClosedLoop moved to the loop component
/// (link pamctl::loop, or pamctl::pamctl). Kept so that code written against it still compiles.

#include <pamctl/loop/closed_loop.hpp>
