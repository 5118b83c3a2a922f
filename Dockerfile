# crashdash web app, after the official Streamlit Docker recipe
# (https://docs.streamlit.io/deploy/tutorials/docker).
#   docker build -t crashdash .
#   docker run -p 8501:8501 -v /path/to/tests:/data:ro crashdash
FROM python:3.11-slim

# curl for the HEALTHCHECK only.
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /app

# Pinned runtime requirements first (cached layer), then the crashdash package itself.
COPY requirements.txt pyproject.toml README.md ./
COPY crashdash ./crashdash
RUN pip install --no-cache-dir -r requirements.txt .

# The app: entry point, pages, bundled samples, Streamlit settings.
COPY app.py ./
COPY pages ./pages
COPY samples ./samples
COPY .streamlit ./.streamlit

# Run as an unprivileged user. Mount a folder of test files at /data to browse it from the Test data page.
RUN useradd --create-home --uid 10001 crashdash && mkdir -p /data && chown crashdash /data
USER crashdash
ENV CRASHDASH_DATA_DIR=/data

EXPOSE 8501

HEALTHCHECK CMD curl --fail http://localhost:8501/_stcore/health || exit 1

ENTRYPOINT ["streamlit", "run", "app.py", "--server.address=0.0.0.0"]
