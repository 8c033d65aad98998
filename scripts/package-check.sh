#!/usr/bin/env bash
# `make package-check` (as root): installs build/wardfleet_*_amd64.deb with apt-get on a bare
# Debian 12 root that has nothing but the package and what it depends on, so that a missing
# runtime dependency shows. There: `wardfleet --version`, `serve --config --check` on the packaged
# configuration, a bad configuration (exit 2 with FILE:LINE), `map places` and `route` (OMPL and
# OctoMap load), the service user and its state folder, then systemd installed and
# `systemd-analyze verify` on the unit.
#
#   scripts/package-check.sh BUILD_DIR
#
# The bare root is made once with debootstrap (minbase) and kept as a tarball at
# $PKG_ROOT.tar (PKG_ROOT default /tmp/wardfleet-pkg-root); every check starts from that tarball,
# never from a root an earlier check installed into. Packages come from this machine's apt sources.
set -euo pipefail
build=${1:?usage: package-check.sh BUILD_DIR}
deb=$(ls -t "$build"/wardfleet_*_amd64.deb 2>/dev/null | head -1)
[[ -n $deb ]] || { echo "package-check: no $build/wardfleet_*_amd64.deb (make package)" >&2; exit 1; }
[[ $(id -u) -eq 0 ]] || { echo "package-check: needs root (debootstrap, chroot)" >&2; exit 1; }
root=${PKG_ROOT:-/tmp/wardfleet-pkg-root}
if [[ ! -f $root.tar ]]; then
  command -v debootstrap >/dev/null || { apt-get update -q >/dev/null; apt-get install -y -q debootstrap >/dev/null; }
  mirror=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/*.sources 2>/dev/null || true)
  [[ -n $mirror ]] || mirror=$(awk '/^deb /{print $2; exit}' /etc/apt/sources.list)
  rm -rf "$root"
  debootstrap --variant=minbase bookworm "$root" "$mirror"
  cp /etc/apt/sources.list.d/*.sources "$root/etc/apt/sources.list.d/" 2>/dev/null || cp /etc/apt/sources.list "$root/etc/apt/"
  [[ -f $root/etc/hosts ]] || printf '127.0.0.1\tlocalhost\n::1\tlocalhost\n' >"$root/etc/hosts"
  tar -C "$root" -cf "$root.tar" .
fi
for d in dev/pts dev sys proc; do umount -l "$root/$d" 2>/dev/null || true; done
rm -rf "$root"; mkdir -p "$root"; tar -C "$root" -xf "$root.tar"
for d in proc sys dev dev/pts; do mount --bind "/$d" "$root/$d"; done
trap 'for d in dev/pts dev sys proc; do umount -l "$root/$d" 2>/dev/null || true; done' EXIT
cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
cp "$deb" "$root/tmp/"
in_root() { chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin TERM=dumb "$@"; }
step() { echo "=== package check: $*"; }

step "apt-get install ./$(basename "$deb")"
in_root apt-get update -q >/dev/null
in_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "/tmp/$(basename "$deb")" </dev/null
step "wardfleet --version"
in_root wardfleet --version
step "wardfleet serve --config /etc/wardfleet/serve.yaml --check"
in_root wardfleet serve --config /etc/wardfleet/serve.yaml --check
step "a bad configuration: exit 2, FILE:LINE"
printf 'domain: 3\nstroe: /var/lib/wardfleet/x.sqlite\n' >"$root/tmp/bad.yaml"
set +e; out=$(in_root wardfleet serve --config /tmp/bad.yaml --check 2>&1); rc=$?; set -e
echo "$out"
[[ $rc -eq 2 && $out == *"/tmp/bad.yaml:2:"*"did you mean 'store'"* ]] ||
  { echo "=== package check: FAILED: a bad configuration gave exit $rc"; exit 1; }
step "the packaged facilities and routes"
in_root wardfleet map places --facility /usr/share/wardfleet/facilities/default_ward.yaml | tail -2
in_root wardfleet route bay_03 radiology | head -3
step "the service user and its state folder"
in_root getent passwd wardfleet
in_root stat -c '%U:%G %a %n' /var/lib/wardfleet
step "conffiles"
in_root cat /var/lib/dpkg/info/wardfleet.conffiles
step "systemd-analyze verify wardfleet-serve.service (systemd installed for the check)"
in_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends systemd </dev/null >/dev/null
in_root systemd-analyze verify /lib/systemd/system/wardfleet-serve.service
echo "=== package check: $(basename "$deb"): all passed"
