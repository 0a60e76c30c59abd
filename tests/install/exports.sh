#!/usr/bin/env bash
# libzmp.so exports its API and nothing else.  The API is read from the
# installed headers, never listed here:
#   declared  every function the headers declare (the compiler's -aux-info)
#   marked    the declarations that carry ZMP_API (on the line of the name)
#   exported  the library's defined dynamic symbols (nm -D --defined-only)
# and the three must be the same set: an exported symbol no header marks is
# an internal leaking out (zmp_la_expm, OSQP's solver), a marked one not
# exported is a user's link error, an unmarked declaration is both.  Each
# installed header must also compile alone, as C11 with the house's warnings
# and as C++ (its extern "C" guard), so that it can be included first.
# Usage: tests/install/exports.sh INCLUDE_DIR LIBZMP_SO
#   (make check-exports: lib/include and build/lib/libzmp.so; the install
#   and package tests run it on what they install.)
set -euo pipefail
inc=${1:?usage: exports.sh INCLUDE_DIR LIBZMP_SO}
so=${2:?usage: exports.sh INCLUDE_DIR LIBZMP_SO}
CC=${CC:-cc}
fail() { echo "exports: FAIL: $*" >&2; exit 1; }
[ -f "$inc/zmp.h" ] || fail "$inc/zmp.h: no such header"
[ -f "$so" ] || fail "$so: no such library"
work=$(mktemp -d /tmp/zmp-exports.XXXXXX)
trap 'rm -rf "$work"' EXIT

cxx=$(command -v "${CXX:-c++}" || command -v clang++ || true)
headers=$(cd "$inc" && ls ./*.h | sed 's|^\./||')
for h in $headers; do
    printf '#include "%s"\n' "$h" > "$work/alone.c"
    "$CC" -std=c11 -Wall -Wextra -Wpedantic -Werror -fsyntax-only -I"$inc" "$work/alone.c" \
        || fail "$h does not compile alone"
    if [ -n "$cxx" ]; then
        "$cxx" -x c++ -std=c++11 -Wall -Wextra -Werror -fsyntax-only -I"$inc" "$work/alone.c" \
            || fail "$h does not compile as C++"
    fi
done

# Every header in one translation unit; -aux-info writes one line per
# function declared, "/* FILE:LINE:NC */ extern TYPE NAME (ARGS);".
for h in $headers; do printf '#include "%s"\n' "$h"; done > "$work/all.c"
"$CC" -std=c11 -fsyntax-only -I"$inc" -aux-info "$work/aux" "$work/all.c"
: > "$work/declared"
: > "$work/marked"
while read -r file line name; do
    echo "$name" >> "$work/declared"
    text=$(sed -n "${line}p" "$file")
    case $text in
        ZMP_API*"$name("*) echo "$name" >> "$work/marked" ;;
        *) echo "exports: $file:$line: $name is declared without ZMP_API" >&2 ;;
    esac
done < <(sed -n 's|^/\* \([^:]*\):\([0-9]*\):[A-Z]* \*/ extern [^(]*[ *]\([A-Za-z_][A-Za-z0-9_]*\) (.*|\1 \2 \3|p' \
    "$work/aux" | awk -v inc="$inc/" 'index($1, inc) == 1')
sort -u -o "$work/declared" "$work/declared"
sort -u -o "$work/marked" "$work/marked"
[ -s "$work/marked" ] || fail "no function in $inc is declared with ZMP_API"
grep -q '^#define ZMP_API __attribute__((visibility("default")))' "$inc"/*.h \
    || fail "ZMP_API is not visibility(\"default\") in $inc"

nm -D --defined-only "$so" | awk '{ print $NF }' | sort -u > "$work/exported"

leaked=$(comm -13 "$work/marked" "$work/exported")
missing=$(comm -23 "$work/marked" "$work/exported")
unmarked=$(comm -23 "$work/declared" "$work/marked")
[ -z "$leaked" ] || fail "$so exports what no header marks ZMP_API: $(echo $leaked)"
[ -z "$missing" ] || fail "$so does not export these ZMP_API functions: $(echo $missing)"
[ -z "$unmarked" ] || fail "declared in $inc without ZMP_API: $(echo $unmarked)"
echo "   $(basename "$so"): exports the $(wc -l < "$work/marked") ZMP_API functions of $(echo $headers) and nothing else"
