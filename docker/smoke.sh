#!/usr/bin/env bash
# Smoke test of the crashdash Docker image, for a lab with a container runtime (Docker, or Podman as `docker`):
#   bash docker/smoke.sh            # build, run, health, an upload, non-root; exit 0 when every step passes
# Steps: (1) build the image; (2) run it with samples/ mounted read-only as the data folder; (3) /_stcore/health
# answers "ok" and Docker's own HEALTHCHECK turns "healthy"; (4) the app runs as a non-root user that cannot write the
# app's files; (5) an upload: a browser upload through Playwright when the host has it (python3 -m playwright and
# Chromium), and always an upload through the app's own code inside the container (streamlit.testing AppTest);
# (6) the data folder (CRASHDASH_DATA_DIR=/data) lists the mounted files.
# Settings: IMAGE (default crashdash:smoke), PORT (default 8599), CHROMIUM (default /usr/bin/chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
IMAGE="${IMAGE:-crashdash:smoke}"
PORT="${PORT:-8599}"
NAME="crashdash-smoke-$$"
CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
URL="http://127.0.0.1:${PORT}"
step() { printf '\n== %s\n' "$*"; }
fail() { printf 'SMOKE FAILED: %s\n' "$*" >&2; exit 1; }

step "1 build ${IMAGE}"
docker build -t "${IMAGE}" .

step "2 run ${NAME} on ${URL} (samples/ as the read-only data folder)"
docker run -d --name "${NAME}" -p "127.0.0.1:${PORT}:8501" -v "${PWD}/samples:/data:ro" "${IMAGE}" >/dev/null
cleanup() { docker logs "${NAME}" >"docker/smoke-server.log" 2>&1 || true; docker rm -f "${NAME}" >/dev/null 2>&1 || true; }
trap cleanup EXIT

step "3 health"
ok=""
for _ in $(seq 1 120); do
  if [ "$(curl -fsS "${URL}/_stcore/health" 2>/dev/null || true)" = "ok" ]; then ok=1; break; fi
  sleep 1
done
[ -n "${ok}" ] || fail "/_stcore/health never answered ok (log: docker/smoke-server.log)"
echo "/_stcore/health: ok"
curl -fsS "${URL}/" | grep -q "<title>" || fail "the app's page did not load"
status=""
for _ in $(seq 1 90); do
  status="$(docker inspect --format '{{.State.Health.Status}}' "${NAME}")"
  [ "${status}" = "healthy" ] && break
  sleep 2
done
[ "${status}" = "healthy" ] || fail "Docker HEALTHCHECK status is '${status}', not healthy"
echo "HEALTHCHECK: ${status}"

step "4 non-root"
uid="$(docker exec "${NAME}" id -u)"
[ "${uid}" != "0" ] || fail "the app runs as root"
echo "runs as uid ${uid} ($(docker inspect --format '{{.Config.User}}' "${IMAGE}"))"
if docker exec "${NAME}" sh -c 'touch /app/app.py 2>/dev/null || touch /app/written 2>/dev/null'; then
  fail "the app's user can write the app's files"
fi
echo "the app's files are read-only for it"

step "5 upload"
if python3 -c "import playwright" 2>/dev/null && [ -x "${CHROMIUM}" ]; then
  python3 - "${URL}" "${CHROMIUM}" <<'PY'
import sys
from pathlib import Path
from playwright.sync_api import expect, sync_playwright

url, chromium = sys.argv[1], sys.argv[2]
sample = Path("samples/synthetic_kelvin_pole_35kmh.csv")
upload = Path("docker/smoke_upload.csv")
upload.write_bytes(sample.read_bytes())
with sync_playwright() as pw:
    browser = pw.chromium.launch(executable_path=chromium, headless=True, args=["--no-sandbox", "--disable-gpu"])
    page = browser.new_page()
    page.set_default_timeout(90_000)
    page.goto(url)
    expect(page.get_by_role("heading", name="Test data", level=1)).to_be_visible()
    page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(str(upload))
    expect(page.locator('[data-testid="stSidebar"]')).to_contain_text(upload.name)
    expect(page.locator('[data-testid="stException"]')).to_have_count(0)
    browser.close()
upload.unlink()
print("browser upload: the uploaded file is the active test")
PY
else
  echo "no Playwright/Chromium on this host: browser upload skipped"
fi
docker exec -w /app "${NAME}" python - <<'PY'
from streamlit.testing.v1 import AppTest

at = AppTest.from_file("app.py", default_timeout=180)
at.run()
data = open("samples/synthetic_kelvin_pole_35kmh.csv", "rb").read()
at.file_uploader(key="uploader").set_value(("smoke_upload.csv", data, "text/csv")).run()
assert not at.exception, [e.value for e in at.exception]
assert at.session_state["test"]["label"] == "smoke_upload.csv", at.session_state["test"]
at.switch_page("pages/crash_pulse.py").run()
assert not at.exception and not at.error, [e.value for e in at.error]
print("in-container upload: read, analysed, Pulse page drawn")
PY

step "6 data folder"
docker exec -w /app "${NAME}" python - <<'PY'
from pages import _cache

names = [p.name for p in _cache.list_data_dir()]
assert "synthetic_kelvin_pole_35kmh.csv" in names, names
print("data folder lists:", ", ".join(names))
PY

printf '\nSMOKE PASSED: %s\n' "${IMAGE}"
