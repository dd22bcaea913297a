#!/usr/bin/env bash
# The README's first command: install, build, and run the end-to-end demo of the planner service.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/bootstrap.sh
bash deploy/build.sh
./build/service/deformctl version
