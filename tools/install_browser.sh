#!/bin/sh
# Headless Chromium for the browser tests (tests/test_report_browser.py; tests/test_explore_browser.py
# and tests/test_replay.py drive it with Playwright) -- Debian's package, run by `make test`.
# Installs it when /usr/bin/chromium is missing and apt-get is usable (root); otherwise does
# nothing and the browser test skips with a message.
set -u
[ -x /usr/bin/chromium ] && exit 0
command -v apt-get >/dev/null 2>&1 || exit 0
[ "$(id -u)" = 0 ] || exit 0
echo "installing chromium for the browser test (apt-get) ..." >&2
export DEBIAN_FRONTEND=noninteractive
{ apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium; } >/dev/null 2>&1 \
    || echo "could not install chromium; the browser test will skip" >&2
exit 0
