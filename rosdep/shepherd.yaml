# rosdep rules for the packages that have no key in ros/rosdistro (8468e88): Python packages,
# and Enki, the paper's simulator, which Debian and Ubuntu package (engine enki).
# Pip keys named and laid out as rosdistro/rosdep/python.yaml names them, ready to be
# offered upstream. Use: rosdep/sources.list.d/50-shepherd.list (see README,
# "Full ROS 2 install"). Versions: requirements.txt.
python3-cma-pip:
  debian:
    pip:
      packages: [cma]
  fedora:
    pip:
      packages: [cma]
  osx:
    pip:
      packages: [cma]
  ubuntu:
    pip:
      packages: [cma]
python3-foxglove-sdk-pip:
  debian:
    pip:
      packages: [foxglove-sdk]
  fedora:
    pip:
      packages: [foxglove-sdk]
  osx:
    pip:
      packages: [foxglove-sdk]
  ubuntu:
    pip:
      packages: [foxglove-sdk]
python3-imageio-ffmpeg-pip:
  debian:
    pip:
      packages: [imageio-ffmpeg]
  fedora:
    pip:
      packages: [imageio-ffmpeg]
  osx:
    pip:
      packages: [imageio-ffmpeg]
  ubuntu:
    pip:
      packages: [imageio-ffmpeg]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  fedora:
    pip:
      packages: [mcap]
  osx:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-pymunk-pip:
  debian:
    pip:
      packages: [pymunk]
  fedora:
    pip:
      packages: [pymunk]
  osx:
    pip:
      packages: [pymunk]
  ubuntu:
    pip:
      packages: [pymunk]
python3-ray-pip:
  debian:
    pip:
      packages: ["ray[client]"]
  fedora:
    pip:
      packages: ["ray[client]"]
  osx:
    pip:
      packages: ["ray[client]"]
  ubuntu:
    pip:
      packages: ["ray[client]"]
enki:
  debian: [libenki-dev, python3-enki2]
  ubuntu: [libenki-dev, python3-enki2]
