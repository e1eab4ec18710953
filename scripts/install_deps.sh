#!/usr/bin/env bash
# Installs the Debian 12 packages pcl_neural_sdf needs and selects OpenBLAS as the system BLAS.
# Idempotent: packages already present are left alone; safe to run again.
set -euo pipefail
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
PKGS=(build-essential cmake pkg-config
      libpcl-dev libflann-dev libeigen3-dev libceres-dev libtorch-dev libvtk9-dev
      libgtest-dev libbenchmark-dev zlib1g-dev libopenmpi-dev
      libopenblas0-pthread xvfb xauth)
# The experiment workflow (workflow/Snakefile) and its pictures: wanted, not needed to build or test (its test skips).
OPTIONAL=(snakemake python3-matplotlib)
# The packages of the arguments that are not installed.
notInstalled () {
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}
mapfile -t missing < <(notInstalled "${PKGS[@]}")
if [ ${#missing[@]} -gt 0 ]; then
  echo "[install_deps] installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "[install_deps] all packages present"
fi
mapfile -t optional < <(notInstalled "${OPTIONAL[@]}")
if [ ${#optional[@]} -gt 0 ]; then
  echo "[install_deps] installing (optional): ${optional[*]}"
  [ ${#missing[@]} -gt 0 ] || $SUDO apt-get update -qq || true
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${optional[@]}" ||
    echo "[install_deps] warning: could not install ${optional[*]}: the workflow (workflow/) will not run here"
fi
# libpcl-dev pulls in ATLAS; LibTorch is ~3x faster with OpenBLAS.
arch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3; do
  target=/usr/lib/$arch/openblas-pthread/$lib
  if [ -e "$target" ]; then
    $SUDO update-alternatives --set "$lib-$arch" "$target" >/dev/null 2>&1 || true
  fi
done
echo "[install_deps] BLAS: $(readlink -f /usr/lib/$arch/libblas.so.3)"
