#!/usr/bin/env bash
# The replay in a real headless Chromium (tests/browser.rs). Installs
# Debian's `chromium` when no browser is found (as root, or through sudo);
# the test starts each browser itself, with its own profile directory,
# and each exits when its page is done.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ -z "${SHOAL_CHROMIUM:-}" ] && ! command -v chromium >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq chromium >/dev/null
fi
# One page at a time: the frame timings are the browser's alone.
cargo test --release --test browser -- --ignored --test-threads=1 --nocapture
