# One image for the whole swarm: the world and every agent are containers of it (deploy/compose.yaml).
# From the repository root:
#   docker build -f deploy/Dockerfile -t skyswarm .
#   docker build -f deploy/Dockerfile --build-arg BASE=registry.example/debian:bookworm -t skyswarm .
# Without a registry, deploy/make-base-image makes a local Debian 12 image tagged debian:bookworm first.
ARG BASE=debian:bookworm

# Build stage: the toolchain and -dev packages (scripts/install-deps --build), a build without the tests at -O2
# (the optimisation the test suite runs at), installed stripped to /opt/skyswarm (bin/ and share/skyswarm/, which
# the binaries find relative to themselves).
# It also lists the Debian packages that hold the shared libraries the binaries load, for the runtime stage
# (deploy/runtime-packages; CI, which has no engine, checks that list in a root of deploy/make-runtime-root).
FROM ${BASE} AS build
COPY scripts/install-deps /src/scripts/install-deps
RUN /src/scripts/install-deps --build && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
      -DSKYSWARM_BUILD_TESTS=OFF \
 && cmake --build /build -j "$(nproc)" \
 && cmake --install /build --prefix /opt/skyswarm --strip \
 && /src/deploy/runtime-packages /opt/skyswarm > /opt/skyswarm/share/skyswarm/runtime-packages \
 && echo "runtime packages:" $(cat /opt/skyswarm/share/skyswarm/runtime-packages)

# Runtime stage: only the packages of those libraries (and iproute2, to look at a container's interfaces).
FROM ${BASE} AS runtime
COPY --from=build /opt/skyswarm/share/skyswarm/runtime-packages /tmp/runtime-packages
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends iproute2 $(cat /tmp/runtime-packages) \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages
COPY --from=build /opt/skyswarm /opt/skyswarm
ENV PATH=/opt/skyswarm/bin:$PATH
WORKDIR /out
CMD ["swarm-world", "--help"]
