#!/usr/bin/env bash
# The Debian package as a site would install it (docs/interfaces.md#packages):
#   scripts/package builds it from this build (lintian, when installed, reports no error);
#   dpkg unpacks it into a throwaway root with its own dpkg database (the maintainer scripts,
#   which would create users on this machine, are checked for syntax, not run);
#   the conffiles are registered, the units start /usr/bin programs that are in the package,
#   the installed sweepd says the build's version and, started from the installed path with the
#   installed /etc/sweep/sweepd.yaml, answers the installed sweepctl over DDS.
# Usage: check_package.sh SOURCE_DIR BUILD_DIR. Exit 77 (skipped) without dpkg-deb.
set -euo pipefail
SRC=$1 BUILD=$2
command -v dpkg-deb >/dev/null && command -v dpkg-shlibdeps >/dev/null ||
  { echo "dpkg-deb/dpkg-shlibdeps not installed: skipped"; exit 77; }
T=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

DEB=$(DIST_DIR="$T/dist" bash "$SRC/scripts/package" "$BUILD" 2>"$T/package.err") || { cat "$T/package.err"; fail "scripts/package failed"; }
cat "$T/package.err"
if command -v lintian >/dev/null; then  # the docs say: no error and no warning
  ! grep -q '^lintian: [EW]: ' "$T/package.err" || fail "lintian reports errors or warnings (above)"
fi
VERSION=$("$BUILD/bin/sweepd" --version)
[ "$DEB" = "$T/dist/sweep_${VERSION}_$(dpkg --print-architecture).deb" ] || fail "package named '$DEB'"
[ "$(dpkg-deb --field "$DEB" Package)" = sweep ] || fail "Package field"
[ "$(dpkg-deb --field "$DEB" Version)" = "$VERSION" ] || fail "Version field is not $VERSION"
dpkg-deb --field "$DEB" Depends | grep -q 'libcycloneddsidl\|libddsc' || fail "Depends lacks Cyclone DDS: $(dpkg-deb --field "$DEB" Depends)"

# Unpack into a throwaway root, registered in its own database.
R=$T/root
mkdir -p "$R/var/lib/dpkg/info" "$R/var/lib/dpkg/updates"
: >"$R/var/lib/dpkg/status"
# (dpkg looks for ldconfig and start-stop-daemon in PATH, which lacks /usr/sbin for users; its
# log goes to the throwaway root, not the machine's /var/log/dpkg.log.)
PATH="$PATH:/usr/sbin:/sbin" dpkg --root="$R" --log="$T/dpkg-root.log" --force-depends --force-not-root \
  --unpack "$DEB" >"$T/dpkg.log" 2>&1 || { cat "$T/dpkg.log"; fail "dpkg --unpack"; }
Q() { dpkg-query --admindir="$R/var/lib/dpkg" "$@"; }
[ "$(Q -W -f='${Status}' sweep)" = "install ok unpacked" ] || fail "status: $(Q -W -f='${Status}' sweep)"
for f in sweepd.yaml bridge.yaml sweep.env cyclonedds-lan.xml; do
  Q -W -f='${Conffiles}\n' sweep | grep -q " /etc/sweep/$f " || fail "/etc/sweep/$f is not a conffile"
done
for b in sweepd sweep-bridge sweepctl sweep-plan; do
  [ -x "$R/usr/bin/$b" ] || fail "/usr/bin/$b not installed"
  [ -f "$R/usr/share/man/man1/$b.1.gz" ] || echo "note: no manual page for $b (help2man missing?)"
done
for u in sweepd sweep-bridge; do
  unit=$R/lib/systemd/system/$u.service
  [ -f "$unit" ] || fail "$u.service not in /lib/systemd/system"
  exe=$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$unit")
  [ "$exe" = "/usr/bin/$u" ] || fail "$u.service starts '$exe'"
  ! grep -q /usr/local "$unit" || fail "$u.service still names /usr/local"
done
[ -f "$R/usr/lib/sysusers.d/sweep.conf" ] && [ -f "$R/usr/lib/sysctl.d/60-sweep-dds.conf" ] || fail "sysusers/sysctl files"
for s in postinst prerm postrm; do
  sh -n "$R/var/lib/dpkg/info/sweep.$s" || fail "$s does not parse"
done
grep -q 'systemctl enable' "$R/var/lib/dpkg/info/sweep.postinst" || fail "postinst does not say how to enable"
! grep -v '^ *echo' "$R/var/lib/dpkg/info/sweep.postinst" | grep -q 'systemctl.*enable\|deb-systemd-helper.*enable' ||
  fail "postinst enables a service"
[ "$("$R/usr/bin/sweepd" --version)" = "$VERSION" ] || fail "installed sweepd --version"

# The installed daemon, with the installed config, serves the installed CLI.
DOMAIN=""
for d in $(seq 210 229); do  # the C++ tests' DomainLock: a lock file per domain, skipped when taken
  if { exec 9>>"/tmp/sweep_test_domain_$d.lock"; } 2>/dev/null && flock -n 9; then DOMAIN=$d; break; fi
done
[ -n "$DOMAIN" ] || fail "no free test domain"
# dpkg puts conffiles in place at configure (which runs postinst): unpacked, they are *.dpkg-new.
etc() { if [ -f "$R/etc/sweep/$1" ]; then echo "$R/etc/sweep/$1"; else echo "$R/etc/sweep/$1.dpkg-new"; fi; }
[ -f "$(etc sweepd.yaml)" ] || fail "no /etc/sweep/sweepd.yaml unpacked"
export CYCLONEDDS_URI=file://$(etc cyclonedds-loopback.xml)
"$R/usr/bin/sweepd" --config "$(etc sweepd.yaml)" --domain "$DOMAIN" --robot pkgtest \
  --store "$T/store" 2>"$T/sweepd.log" &
pids+=($!)
out=""
for _ in $(seq 1 30); do
  if out=$("$R/usr/bin/sweepctl" --domain "$DOMAIN" --robot pkgtest --timeout 2 --json status 2>"$T/ctl.err"); then break; fi
  out=""
  sleep 0.5
done
[ -n "$out" ] || { cat "$T/sweepd.log" "$T/ctl.err"; fail "the installed sweepctl got no status from the installed sweepd"; }
python3 -c "import json,sys; d=json.loads(sys.argv[1]); assert d['version']=='$VERSION' and d['robot']=='pkgtest', d" "$out" ||
  fail "status: $out"
echo "ok: $DEB ($(du -h "$DEB" | cut -f1)), unpacked, sweepd $VERSION from /usr/bin served status on domain $DOMAIN"
