# crashdash web app, after the official Streamlit Docker recipe
# (https://docs.streamlit.io/deploy/tutorials/docker).
#   docker build -t crashdash .
#   docker run -p 8501:8501 -v /path/to/tests:/data:ro crashdash
# docker/smoke.sh builds, runs and checks it (health, non-root, uploads, memory, the data folder, a restart); .ci/run
# runs it on every submission.
# BASE_IMAGE: the official python:3.11-slim; a machine without Docker Hub passes the stand-in that
# docker/make-base.sh makes (Debian bookworm with its Python 3.11):  --build-arg BASE_IMAGE=$(bash docker/make-base.sh)
ARG BASE_IMAGE=python:3.11-slim
FROM ${BASE_IMAGE}

# curl for the HEALTHCHECK only.
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl \
    && rm -rf /var/lib/apt/lists/*

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1

WORKDIR /app

# Pinned runtime requirements first, in a layer of their own (a code change does not reinstall them), then the
# crashdash package itself.
COPY requirements.txt ./
RUN pip install -r requirements.txt
COPY pyproject.toml README.md ./
COPY crashdash ./crashdash
RUN pip install --no-deps .

# The app: entry point, its pages (pages/: a URL path never equals a page file's stem, see app.py), the bundled
# samples (the synthetic pole test and the real NHTSA test 7292 in samples/nhtsa-7292-taurus/), Streamlit settings.
# Everything is owned by root and only readable by the app's user: the app writes nothing in /app.
COPY app.py ./
COPY pages ./pages
COPY samples ./samples
COPY .streamlit ./.streamlit
RUN chmod -R a+rX,go-w /app

# Run as an unprivileged user. Mount a folder of test files at /data (read-only is enough) to browse it from the
# Test data page; paths are resolved inside it, links out of it and non-regular files are refused.
RUN useradd --create-home --uid 10001 --user-group crashdash && mkdir -p /data && chown crashdash:crashdash /data
USER 10001:10001
# MALLOC_ARENA_MAX=2: glibc keeps fewer per-thread arenas of freed memory (Streamlit runs each session's script in its
# own thread); 30 sessions in a row, each uploading 20 MB, settled 50-70 MiB lower (benchmarks/bench_app_memory.py).
ENV CRASHDASH_DATA_DIR=/data \
    CRASHDASH_APP_CACHE_MB=512 \
    CRASHDASH_MAX_FILE_MB=200 \
    CRASHDASH_MAX_UPLOAD_MB=200 \
    MALLOC_ARENA_MAX=2

EXPOSE 8501

HEALTHCHECK --interval=30s --timeout=5s --start-period=40s --retries=3 \
    CMD curl --fail --silent http://localhost:8501/_stcore/health || exit 1

ENTRYPOINT ["streamlit", "run", "app.py", "--server.address=0.0.0.0", "--server.port=8501", "--server.fileWatcherType=none"]
