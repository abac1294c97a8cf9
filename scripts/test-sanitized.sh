#!/usr/bin/env bash
# Builds with AddressSanitizer + UndefinedBehaviorSanitizer (CMake preset "sanitize", into
# build-sanitize/) and runs the test suite under them, less the long physics checks (CTest label
# `long`: minutes each under the sanitizers; the short cases and test_shipped_cases step the
# scenes and terms they run), the kill-anywhere soak (label `soak`: the restart test runs the
# same restart paths under the sanitizers), and the postproc and ParaView scripts with their runs
# (label `script`: they test Python against spam-run's files; the release suite runs them).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
cd "$root"
[ -f build-sanitize/CMakeCache.txt ] || cmake --preset sanitize >/dev/null
cmake --build --preset sanitize -j "$(nproc)"
ctest --preset sanitize -j "$(nproc)" --label-exclude "long|soak|script" "$@"
