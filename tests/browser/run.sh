#!/usr/bin/env bash
# The replay in a real headless Chromium (tests/browser.rs). Installs
# Debian's `chromium` with apt-get when no browser is found (fails with a
# message when it cannot); the test starts each browser itself, with its
# own profile directory, and each exits when its page is done.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ -z "${SHOAL_CHROMIUM:-}" ] && ! command -v chromium >/dev/null 2>&1; then
    echo "browser: installing chromium" >&2
    if ! { command -v apt-get >/dev/null 2>&1 &&
        apt-get update -qq >/dev/null &&
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }; then
        echo "browser: FAILED: cannot install chromium with apt-get (or set SHOAL_CHROMIUM)" >&2
        exit 1
    fi
fi
# One page at a time: the frame timings are the browser's alone.
cargo test --release --test browser -- --ignored --test-threads=1 --nocapture
