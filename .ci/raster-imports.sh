#!/usr/bin/env bash
# The import rules of src/raster/ (see its module docs): every file is one stage, and
#   1. no file names an item of its parent module file: in a file of src/raster/ (other than mod.rs) every
#      `super::X` / `crate::raster::X` path, in a `use` or inline, names a module X declared in
#      src/raster/mod.rs, never an item defined there (`super::Shading`, `super::*`); in a file of
#      src/raster/lanes/, likewise for src/raster/lanes/mod.rs (`super::X`) and src/raster/mod.rs
#      (`super::super::X`, `crate::raster::X`);
#   2. no two files import each other, and more generally the files' imports have no cycle (`lanes::x` paths
#      count as imports of src/raster/lanes/x.rs).
# Paths are read from code only: comments are dropped, and so is every file's `mod tests` (a test may drive
# any stage). Prints the import graph (each file and the files it imports), then the violations; exits 1 if
# there are any. Needs only bash, grep and awk.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=src/raster

# The modules each module file declares.
mods() { sed -n -E 's/^[[:space:]]*(pub(\([a-z]+\))?[[:space:]]+)?mod[[:space:]]+([a-z_0-9]+)[[:space:]]*;.*/\3/p' "$1" | tr '\n' ' '; }
raster_mods=$(mods "$dir/mod.rs")
lanes_mods=""
[[ -f $dir/lanes/mod.rs ]] && lanes_mods=$(mods "$dir/lanes/mod.rs")

files=$(find "$dir" -name '*.rs' ! -path "$dir/mod.rs" | sort)

# shellcheck disable=SC2086
awk -v raster_mods="$raster_mods" -v lanes_mods="$lanes_mods" -v dir="$dir" '
function file_id(path,   p) {
    p = path
    sub("^" dir "/", "", p)
    sub(/\.rs$/, "", p)
    sub(/\/mod$/, "", p)
    return p
}
# A path names `name` under `base` ("" for src/raster/mod.rs, "lanes" for src/raster/lanes/mod.rs).
function target(from, base, name) {
    if (base == "") {
        if (name in RMOD) { edge(from, name); return }
        bad[++nbad] = from ".rs: names `" name "`, an item of src/raster/mod.rs (import it from the file that defines it)"
    } else {
        if (name in LMOD) { edge(from, "lanes/" name); return }
        bad[++nbad] = from ".rs: names `" name "`, an item of src/raster/lanes/mod.rs"
    }
}
function edge(a, b) {
    if (a == b) return
    if (!((a, b) in E)) { E[a, b] = 1; deps[a] = deps[a] " " b }
}
# `t` is the text right after `PREFIX::`: a name (maybe `lanes::name`), `*`, or a `{...}` group of paths.
function emit(from, t, base,   i, ch, depth, inner, elem, name, rest) {
    sub(/^[ \t]+/, "", t)
    if (substr(t, 1, 1) == "{") {
        depth = 0
        for (i = 1; i <= length(t); i++) {
            ch = substr(t, i, 1)
            if (ch == "{") depth++
            else if (ch == "}") { depth--; if (depth == 0) break }
        }
        inner = substr(t, 2, i - 2)
        depth = 0; elem = ""
        for (i = 1; i <= length(inner); i++) {
            ch = substr(inner, i, 1)
            if (ch == "{") depth++
            else if (ch == "}") depth--
            if (ch == "," && depth == 0) { emit(from, elem, base); elem = "" } else elem = elem ch
        }
        if (elem ~ /[^ \t]/) emit(from, elem, base)
        return
    }
    if (t ~ /^super[ \t]*::/) {  # `super::{super::x}`: one level up
        sub(/^super[ \t]*::/, "", t)
        if (base == "lanes") emit(from, t, "")
        return
    }
    if (match(t, /^[A-Za-z_][A-Za-z0-9_]*/)) { name = substr(t, 1, RLENGTH); rest = substr(t, RLENGTH + 1) }
    else if (substr(t, 1, 1) == "*") { name = "*"; rest = "" }
    else return
    if (base == "" && name == "lanes" && rest ~ /^[ \t]*::/) {
        sub(/^[ \t]*::/, "", rest)
        emit(from, rest, "lanes")
        return
    }
    target(from, base, name)
}
# Every `super::`, `super::super::` and `crate::raster::` path in the code of file `id` (nested: in lanes/).
function scan(id, nested, text,   pre, ups, base) {
    while (match(text, /(super::)+|crate::raster::/)) {
        pre = substr(text, RSTART, RLENGTH)
        text = substr(text, RSTART + RLENGTH)
        if (pre == "crate::raster::") base = ""
        else {
            ups = RLENGTH / 7
            if (!nested && ups == 1) base = ""
            else if (nested && ups == 1) base = "lanes"
            else if (nested && ups == 2) base = ""
            else continue  # outside src/raster
        }
        emit(id, text, base)
        text = past_group(text)
    }
}
# `text` without a leading `{...}` group (already read by `emit`).
function past_group(text,   i, ch, depth) {
    sub(/^[ \t]+/, "", text)
    if (substr(text, 1, 1) != "{") return text
    depth = 0
    for (i = 1; i <= length(text); i++) {
        ch = substr(text, i, 1)
        if (ch == "{") depth++
        else if (ch == "}") { depth--; if (depth == 0) break }
    }
    return substr(text, i + 1)
}
BEGIN {
    n = split(raster_mods, a, " "); for (i = 1; i <= n; i++) RMOD[a[i]] = 1
    n = split(lanes_mods, a, " "); for (i = 1; i <= n; i++) LMOD[a[i]] = 1
}
FNR == 1 {
    if (cur != "") scan(cur, curnested, code)
    cur = file_id(FILENAME); nodes[++nn] = cur; node[cur] = 1
    # A file under lanes/ (not lanes/mod.rs itself, whose `super` is src/raster).
    curnested = (FILENAME ~ "^" dir "/lanes/" && FILENAME !~ /\/mod\.rs$/)
    code = ""; intests = 0
}
/^mod tests/ { intests = 1 }
!intests { line = $0; sub(/\/\/.*/, "", line); code = code " " line }
END {
    if (cur != "") scan(cur, curnested, code)
    print "import graph of " dir "/ (code outside the tests; each file: the files it imports)"
    for (i = 1; i <= nn; i++) {
        f = nodes[i]; d = deps[f]
        printf "  %-18s -> %s\n", f, (d == "" ? "(none)" : substr(d, 2))
    }
    # Layers: a file joins the first layer after all the files it imports; what never joins lies on or behind
    # a cycle.
    left = nn; layer = 0
    while (left > 0) {
        now = ""
        for (i = 1; i <= nn; i++) {
            f = nodes[i]
            if (f in gone) continue
            ok = 1
            n = split(deps[f], a, " ")
            for (j = 1; j <= n; j++) if ((a[j] in node) && !(a[j] in gone)) ok = 0
            if (ok) now = now " " f
        }
        if (now == "") break
        layer++
        printf "  layer %d:%s\n", layer, now
        n = split(now, a, " ")
        for (j = 1; j <= n; j++) gone[a[j]] = 1
        left -= n
    }
    for (k in E) {
        split(k, p, SUBSEP)
        if (p[1] < p[2] && ((p[2], p[1]) in E)) bad[++nbad] = p[1] ".rs and " p[2] ".rs import each other"
    }
    if (left > 0) {
        s = ""
        for (i = 1; i <= nn; i++) if (!(nodes[i] in gone)) s = s " " nodes[i]
        bad[++nbad] = "import cycle among:" s
    }
    if (nbad > 0) {
        print "FAILED:"
        for (i = 1; i <= nbad; i++) print "  " bad[i]
        exit 1
    }
    print "OK: no file names an item of its parent module file, and the imports have no cycle"
}
' $files
