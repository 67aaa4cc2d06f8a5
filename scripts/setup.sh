#!/usr/bin/env bash
# Installs what revreplay needs from Debian's archive (if missing), then configures and builds
# it in ./build (Release, -O3, portable x86-64; the Python module in build/python). Safe to run again.
# python3-venv, python3-pip, python3-setuptools and python3-wheel are what `pip install .` needs
# offline (pyproject.toml; --no-build-isolation), python3-tqdm revreplay.run's progress bar.
set -euo pipefail
cd "$(dirname "$0")/.."
pkgs=(build-essential cmake pkg-config libsundials-dev libeigen3-dev libode-dev
      libboost-program-options-dev libssl-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev
      python3-matplotlib python3-scipy python3-numpy python3-pandas
      python3-dev pybind11-dev python3-pybind11 libhdf5-dev python3-h5py ffmpeg python3-pil locales
      python3-tqdm python3-venv python3-pip python3-setuptools python3-wheel git)
# ROS 1 for the ros room (docs/ros.md): roscpp, rosbag, the message headers, and the master,
# roslaunch, rostopic, rosbag and rospy that the ROS tests run.
pkgs+=(libroscpp-dev librosbag-dev libgeometry-msgs-dev libsensor-msgs-dev libstd-msgs-dev libnav-msgs-dev
       libros-rosgraph-msgs-dev libstd-srvs-dev python3-rosmaster python3-roslaunch python3-rostopic
       python3-rosservice python3-rospy python3-rosbag python3-geometry-msgs python3-sensor-msgs
       python3-std-msgs python3-nav-msgs)
missing=()
for p in "${pkgs[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p"); done
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
# A locale with a decimal comma, for the tests that numbers do not depend on the locale
# (LocaleIndependence.*, Python.ModuleEqualsCli's LocaleIndependence).
if ! locale -a 2>/dev/null | grep -qix 'de_DE\.utf-\?8'; then
  echo "setup: generating the de_DE.UTF-8 locale" >&2
  $SUDO sed -i 's/^# *\(de_DE\.UTF-8 UTF-8\)/\1/' /etc/locale.gen
  $SUDO locale-gen >/dev/null
fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)"
