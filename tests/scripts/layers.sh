#!/usr/bin/env bash
# The include rule of docs/design.md holds for the tree, and the check does catch a violation:
# a copy of the rules with one lower-layer file including a higher layer must fail.
set -euo pipefail
src=$1
py=/usr/bin/python3
"$py" "$src/scripts/check_layers.py" "$src"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/docs" "$tmp/otql/ot" "$tmp/otql/core" "$tmp/agents"
cp "$src/docs/design.md" "$tmp/docs/"
printf '#include "otql/core/config.h"\n' > "$tmp/otql/ot/fine.h"
"$py" "$src/scripts/check_layers.py" "$tmp" || { echo "FAIL: a clean tree was refused"; exit 1; }
printf '#include "agents/agent.h"\n' > "$tmp/otql/ot/bad.h"
printf '#include "otql/ot/sinkhorn.h"\n' > "$tmp/otql/core/bad.h"
set +e; out=$("$py" "$src/scripts/check_layers.py" "$tmp" 2>&1); rc=$?; set -e
[ "$rc" -eq 1 ] || { echo "FAIL: violations not caught (rc $rc): $out"; exit 1; }
grep -q 'otql/ot/bad.h:1: otql/ot/ may not include agents/' <<<"$out" || { echo "FAIL: $out"; exit 1; }
grep -q 'otql/core/bad.h:1: otql/core/ may not include otql/ot/' <<<"$out" || { echo "FAIL: $out"; exit 1; }
echo "layers: ok"
