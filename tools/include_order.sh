#!/usr/bin/env bash
# Fails when a source's #include lines are not in the order .clang-format gives (the include order check of
# issue 12; the rest of the formatting is not checked). Usage: tools/include_order.sh [clang-format]
set -u
cd "$(dirname "$0")/.."
format=${1:-clang-format}
bad=0
for f in $( (git ls-files '*.cpp' '*.hpp' 2>/dev/null || find . -name '*.[ch]pp' -not -path './build*') | sort -u); do
  if ! diff -q <(grep '^#include' "$f") <("$format" --style=file "$f" | grep '^#include') > /dev/null; then
    echo "$f: #include lines not in .clang-format's order (clang-format -i $f)"
    bad=1
  fi
done
[ $bad = 0 ] && echo "include order: every source as .clang-format orders it"
exit $bad
