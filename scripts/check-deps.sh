#!/usr/bin/env bash
# Checks that a configured build tree takes nothing from this machine by luck: every library its
# link lines name, and (with --headers, after a build) every system header its objects include,
# belongs to a Debian package that scripts/install-deps.sh installs, that is, to one of the
# packages it lists or to what those depend on. apt-get installs with --no-install-recommends,
# so that dependency closure is exactly what a fresh Debian 12 machine will have.
#
#   scripts/check-deps.sh BUILD_DIR [--headers]
#
# Exit status 0 when complete; 1 with one line per offending file, naming the target or object
# that needs it and, when this machine has it, the package to add to install-deps.sh.
set -euo pipefail
build=${1:?usage: check-deps.sh BUILD_DIR [--headers]}
headers=${2:-}
here=$(cd "$(dirname "$0")" && pwd)

listed=$("$here/install-deps.sh" --list)
# The dependency closure of the listed packages among the installed ones (Depends and
# Pre-Depends; not Recommends, which install-deps.sh does not install).
# shellcheck disable=SC2086
closure=$(apt-cache depends --recurse --installed --no-recommends --no-suggests --no-conflicts \
  --no-breaks --no-replaces --no-enhances $listed 2>/dev/null | grep -v '^ ' | tr -d '<>' |
  sed 's/:.*//' | sort -u)
in_closure() { grep -qxF "$1" <<<"$closure"; }

# Which package installed each file: one index of dpkg's file lists ("PATH<TAB>PACKAGE").
index=$(mktemp); trap 'rm -f "$index"' EXIT
awk '{n = FILENAME; sub(/.*\//, "", n); sub(/\.list$/, "", n); sub(/:.*/, "", n); print $0 "\t" n}' \
  /var/lib/dpkg/info/*.list >"$index"
owned_by() { awk -F'\t' -v p="$1" '$1 == p { print $2; found = 1; exit } END { exit !found }' "$index"; }

# The package that owns a file, tried as given and with /usr/ merged or unmerged; an unowned
# symlink (an alternative such as liblapack.so) is followed one link at a time, so that the
# package answering is the one that installs the name the linker uses, not its final target.
owner() {
  local f=$1 alt p i
  for ((i = 0; i < 10; ++i)); do
    alt=${f#/usr}
    [[ $alt == "$f" ]] && alt=/usr$f
    owned_by "$f" || owned_by "$alt" && return 0
    [[ -L $f ]] || return 1
    p=$(readlink "$f")
    [[ $p == /* ]] || p=$(dirname "$f")/$p
    f=$p
  done
  return 1
}

problems=()
check_file() {  # FILE WHO
  local file=$1 who=$2 pkg
  if ! pkg=$(owner "$file"); then
    problems+=("$who: $file belongs to no Debian package (built by hand or copied in?)")
  elif ! in_closure "$pkg"; then
    problems+=("$who: $file comes from package $pkg, which scripts/install-deps.sh neither lists nor pulls in: add $pkg to its list")
  fi
}

# Link lines: build.ninja (Ninja) or each target's link.txt (Unix Makefiles).
declare -A seen=()
search_dirs=$(gcc -print-search-dirs | sed -n 's/^libraries: =//p' | tr ':' '\n')
resolve_l() {  # NAME -> path of libNAME.so or libNAME.a on the linker's search path, or nothing
  local d
  while read -r d; do
    for f in "$d/lib$1.so" "$d/lib$1.a"; do [[ -e $f ]] && { realpath -s "$f"; return 0; }; done
  done <<<"$search_dirs"
  return 1
}
scan_link() {  # WHO LINE
  local who=$1 tok path
  for tok in $2; do
    case $tok in
      -l*) tok=${tok#-l}
           [[ -n ${seen[l$tok]:-} ]] && continue; seen[l$tok]=1
           if path=$(resolve_l "$tok"); then
             check_file "$path" "$who (-l$tok)"
           else
             problems+=("$who: the link line names -l$tok, and no lib$tok.so or lib$tok.a is installed: add the Debian package that holds it to scripts/install-deps.sh (on a machine that has it: dpkg -S lib$tok.so)")
           fi ;;
      /*.so|/*.so.*|/*.a)
           [[ -n ${seen[$tok]:-} ]] && continue; seen[$tok]=1
           if [[ -e $tok ]]; then check_file "$tok" "$who"
           else problems+=("$who: the link line names $tok, which is not installed: add the Debian package that holds it to scripts/install-deps.sh"); fi ;;
    esac
  done
}
if [[ -f $build/build.ninja ]]; then
  target=
  while IFS= read -r line; do
    case $line in
      build\ *) target=${line#build }; target=${target%%:*}; target=${target%% *}; target=${target##*/} ;;
      "  LINK_LIBRARIES = "*) scan_link "$target" "${line#  LINK_LIBRARIES = }" ;;
    esac
  done <"$build/build.ninja"
else
  while IFS= read -r f; do
    t=${f%/link.txt}; t=${t##*/}; t=${t%.dir}
    scan_link "$t" "$(cat "$f")"
  done < <(find "$build" -name link.txt -path '*CMakeFiles*')
fi
links=${#seen[@]}

# Headers: every file outside the source and build trees that an object was compiled against
# (Ninja's dependency log; needs a completed build).
nheaders=0
if [[ $headers == --headers ]]; then
  command -v ninja >/dev/null && [[ -f $build/.ninja_deps ]] ||
    { echo "check-deps: --headers needs a Ninja build tree that has been built" >&2; exit 1; }
  src=$(cd "$here/.." && pwd)
  mapfile -t files < <(ninja -C "$build" -t deps 2>/dev/null | sed -n 's/^    //p' |
    grep '^/' | grep -v "^$src/" | grep -v "^$(cd "$build" && pwd)/" | sort -u)
  nheaders=${#files[@]}
  # One pass over the index for the lot; a header it does not name is then looked at alone.
  declare -A pkg_of=()
  while IFS=$'\t' read -r f p; do pkg_of[$f]=$p; done < <(
    printf '%s\n' "${files[@]}" | awk -F'\t' 'NR == FNR { want[$1] = 1; next } ($1 in want) { print }' - "$index")
  declare -A bad_pkg=()
  for f in "${files[@]}"; do
    p=${pkg_of[$f]:-}
    if [[ -z $p ]]; then
      p=$(owner "$f") || { problems+=("headers: $f belongs to no Debian package"); continue; }
    fi
    in_closure "$p" || bad_pkg[$p]=$f
  done
  for p in "${!bad_pkg[@]}"; do
    problems+=("headers: ${bad_pkg[$p]} (and maybe more) comes from package $p, which scripts/install-deps.sh neither lists nor pulls in: add $p to its list")
  done
fi

if [[ ${#problems[@]} -gt 0 ]]; then
  printf 'check-deps: %s\n' "${problems[@]}" >&2
  echo "check-deps: ${#problems[@]} problem(s); see DEVELOPERS.md, \"Adding a dependency\"" >&2
  exit 1
fi
echo "check-deps: $links link-line libraries${headers:+ and $nheaders system headers} all come from the packages install-deps.sh installs"
