# Reproducible otql environment: Debian bookworm packages only (scripts/setup.sh), Release build,
# and the quickstart demo as the default command.
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /otql
COPY scripts/setup.sh scripts/setup.sh
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends ca-certificates && scripts/setup.sh \
    && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build build -j"$(nproc)"
CMD ["scripts/quickstart.sh"]
