#!/usr/bin/env bash
# The Python wheel, as a user outside the tree gets it: built from python/
# (pip wheel), installed into a fresh venv in a temporary directory, then
# its console scripts run there with no ZMP_* variable and no tree in reach.
# $1: where to keep the wheel and the outputs (default build/package/wheel).
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-$repo/build/package/wheel}
fail() { echo "wheel test: FAIL: $*" >&2; exit 1; }
rm -rf "$out"; mkdir -p "$out"
work=$(mktemp -d /tmp/zmp-wheel-test.XXXXXX)
trap 'rm -rf "$work"' EXIT

# setuptools keeps python/build/ between builds: a module moved or deleted
# since would ship again from there
rm -rf "$repo/python/build"
"$repo/.venv/bin/pip" wheel -q --no-deps -w "$out" "$repo/python" > "$out/build.log" 2>&1 \
    || { tail -20 "$out/build.log"; fail "pip wheel"; }
whl=$(ls "$out"/zmptools-*.whl)
echo "   built $(basename "$whl")"
ver=$(basename "$whl" | cut -d- -f2)
[ "$ver" = "$(cat "$repo/VERSION")" ] || fail "wheel version $ver, VERSION $(cat "$repo/VERSION")"
listing=$(python3 -m zipfile -l "$whl")
for f in zmptools/py.typed zmptools/_libzmp.so zmptools/data/dbc/zmp.dbc zmptools/data/vehicles/gmc2500-1989.ini; do
    echo "$listing" | grep -q " *$f " || echo "$listing" | grep -q "^$f" || fail "$f not in the wheel"
done
# The bundled library exports the API of the tree's headers and nothing else.
python3 -m zipfile -e "$whl" "$work/unpacked"
bash "$repo/tests/install/exports.sh" "$repo/lib/include" "$work/unpacked/zmptools/_libzmp.so"

python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q "$whl" > "$out/install.log" 2>&1 || { tail -20 "$out/install.log"; fail "pip install"; }
echo "   installed into a fresh venv in $work"
cd "$work"
export MPLBACKEND=Agg
unset ZMP_LIB ZMP_DBC PYTHONPATH
bin=$work/venv/bin
"$bin/zmp-replay" -o x.log 2>&1 | sed 's/^/   zmp-replay -o x.log: /'
n=$("$bin/zmp-decode" x.log | tee decoded.txt | wc -l)
[ "$n" -gt 100 ] && ! grep -q BAD-CRC decoded.txt || fail "zmp-decode x.log: $n lines"
echo "   zmp-decode x.log: $n frames, e.g. $(sed -n 3p decoded.txt)"
"$bin/zmp-plot" x.log -o x.png 2>&1 | sed 's/^/   /'
[ "$(head -c 4 x.png | od -An -c | tr -d ' ')" = "211PNG" ] || fail "zmp-plot wrote no PNG"
"$bin/zmp-plant" --help > /dev/null || fail "zmp-plant --help"
"$bin/zmp-validate" --help > /dev/null || fail "zmp-validate --help without the [validate] extra"
rc=0; msg=$("$bin/zmp-validate" table 2>&1) || rc=$?
[ $rc -eq 2 ] && [ "$(echo "$msg" | wc -l)" -eq 1 ] && echo "$msg" | grep -q "zmptools\[validate\]" \
    || fail "zmp-validate without the extra: exit $rc: $msg"
echo "   zmp-validate without the extra: $msg"
"$bin/python" -c "import zmptools, zmptools.lib as z; print('   zmptools', zmptools.__version__, 'libzmp', z._find_library())"
cp x.log x.png decoded.txt "$out/"
