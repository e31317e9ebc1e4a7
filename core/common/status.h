// Status helpers. Abseil 20220623 has no RETURN_IF_ERROR, so we keep a small
// local set: user-caused errors travel as absl::Status, broken invariants abort.
#pragma once

#include <cstdio>
#include <cstdlib>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define SCN_STATUS_CONCAT_INNER(a, b) a##b
#define SCN_STATUS_CONCAT(a, b) SCN_STATUS_CONCAT_INNER(a, b)

// Returns from the enclosing function if `expr` (an absl::Status) is not OK.
#define SCN_RETURN_IF_ERROR(expr)                  \
  do {                                             \
    ::absl::Status scn_status_tmp_ = (expr);       \
    if (!scn_status_tmp_.ok()) return scn_status_tmp_; \
  } while (0)

// `lhs = value of expr` where expr is an absl::StatusOr<T>; returns its status
// from the enclosing function on error.
#define SCN_ASSIGN_OR_RETURN(lhs, expr) \
  SCN_ASSIGN_OR_RETURN_IMPL(SCN_STATUS_CONCAT(scn_statusor_, __LINE__), lhs, expr)
#define SCN_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()

// Always-on invariant check for internal bugs (never for user input).
#define SCN_CHECK(cond)                                                          \
  do {                                                                           \
    if (!(cond)) {                                                               \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                              \
    }                                                                            \
  } while (0)
