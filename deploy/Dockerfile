# The smcplan release binary on a slim base, with the shipped worlds.
#   docker build -f deploy/Dockerfile -t smcplan .
# Build stage: the toolchain and the whole source tree.
FROM rust:1-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY assets assets
RUN cargo build --release --locked --bin smcplan

# Run stage: the binary and the worlds only.
FROM debian:bookworm-slim
COPY --from=build /src/target/release/smcplan /usr/local/bin/smcplan
COPY worlds /worlds
WORKDIR /work
ENTRYPOINT ["smcplan"]
CMD ["--help"]
