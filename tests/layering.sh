#!/usr/bin/env bash
# layering: fails when a file includes a header of a higher layer.
# The order, lowest first (README, "Architecture"):
#   base < physics < io < camera < render, plot < app < cli
# The physics core includes only base/ and physics/; render/ and plot/ are
# siblings and include neither each other. One pass of awk over the include
# lines of every file under src/ and include/.
set -u
cd "$(dirname "$0")/.."
files=$(find src include -name "*.[ch]" -o -name "*.def" | sort)
n=$(echo "$files" | wc -l)
grep -H -E '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[a-z]+/' $files | awk -v n="$n" '
BEGIN {
    split("base physics io camera render plot app cli", L, " ")
    r["base"] = 0; r["physics"] = 1; r["io"] = 2; r["camera"] = 3; r["render"] = 4; r["plot"] = 4
    r["app"] = 5; r["cli"] = 6
    bad = 0
}
{
    split($0, a, ":"); file = a[1]
    split(file, p, "/"); layer = p[2]
    match($0, /"[a-z]+\//); inc = substr($0, RSTART + 1, RLENGTH - 2)
    match($0, /"[^"]+"/); hdr = substr($0, RSTART + 1, RLENGTH - 2)
    if (!(layer in r)) { printf "layering: %s: not in a known layer\n", file; bad = 1; next }
    if (!(inc in r)) { printf "layering: %s includes %s of no known layer\n", file, hdr; bad = 1; next }
    if (r[inc] > r[layer]) { printf "layering: %s (%s) includes %s, a higher layer (%s)\n", file, layer, hdr, inc; bad = 1 }
    else if (layer == "physics" && inc != "physics" && inc != "base") {
        printf "layering: %s: the physics core may include only base/ and physics/, not %s\n", file, hdr; bad = 1 }
    else if (r[layer] == 4 && r[inc] == 4 && inc != layer) {
        printf "layering: %s (%s) includes %s: render and plot are siblings\n", file, layer, hdr; bad = 1 }
}
END { if (!bad) printf "layering: ok (%d files)\n", n; exit bad }'
