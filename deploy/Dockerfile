# syntax=docker/dockerfile:1
#
# An image with the edmik binary, built from this checkout. Build it from the
# checkout's root (the build context is the whole checkout):
#
#     docker build -f deploy/Dockerfile -t edmik:latest .
#
# then tag and push it to the registry your cluster pulls from, and put that
# name in the manifests' `image:` fields.
#
# What it fetches: the two official base images (`rust` to build, a slim
# Debian to run), and, in `cargo build --locked`, exactly the crates pinned
# in Cargo.lock, from the registry your cargo is configured for, as any build
# of the checkout does. Nothing else: no package installs, no downloads.
# For an offline build, vendor the crates first (`cargo vendor`) and point
# cargo at them in .cargo/config.toml, as its output says.
#
# deploy/Dockerfile.dockerignore keeps target/ and .git out of the build
# context (BuildKit reads it; the legacy builder ignores it and only sends a
# larger context).

# Build stage: the official Rust image. 1.89 is the crate's rust-version;
# any newer 1.x works too.
FROM rust:1.89-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin edmik

# Run stage: the same Debian release as the build image (same glibc), slim.
# It keeps /bin/sh, ls, wc, sleep and tar, which the Kubernetes manifests
# and `kubectl cp` use.
FROM debian:bookworm-slim
COPY --from=build /src/target/release/edmik /usr/local/bin/edmik
ENTRYPOINT ["edmik"]
CMD ["--help"]
