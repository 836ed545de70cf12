#!/usr/bin/env bash
# clang-format (.clang-format) over every tracked C and C++ file.
#   tools/format.sh           rewrites the files in place
#   tools/format.sh --check   changes nothing; lists the files that differ and exits 1 if any
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null 2>&1; then
  echo "format: clang-format is missing (tools/setup.sh installs it)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.c')
if [ "${1:-}" = "--check" ]; then
  differing=()
  for file in "${files[@]}"; do
    if ! clang-format --style=file "$file" | cmp -s - "$file"; then
      differing+=("$file")
    fi
  done
  if [ ${#differing[@]} -gt 0 ]; then
    echo "format: ${#differing[@]} file(s) differ from clang-format (run tools/format.sh):" >&2
    printf '  %s\n' "${differing[@]}" >&2
    exit 1
  fi
  echo "format: ${#files[@]} files match clang-format"
elif [ $# -eq 0 ]; then
  clang-format --style=file -i "${files[@]}"
else
  echo "usage: tools/format.sh [--check]" >&2
  exit 2
fi
