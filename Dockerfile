# posetransfer-server in a container (also carries the CLI and the trainer).
# Two stages: `build` installs the toolchain and builds with the project's own scripts;
# the runtime stage gets only the Debian packages that own the shared libraries the
# binaries link (ldd + dpkg -S, listed by deploy/runtime-packages.sh), a non-root user and
# the shipped models. Build: see deploy/README.md (podman or docker).
FROM debian:bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh --no-test-tools
COPY . .
# A ccache directory can be mounted here to reuse compilations (deploy/container-test.sh).
ENV CCACHE_DIR=/ccache
RUN scripts/build.sh posetransfer-server posetransfer posetransfer-train posetransfer-synth \
      posetransfer-meshtool \
 && mkdir -p /out/bin \
 && cp build/bin/posetransfer-server build/bin/posetransfer build/bin/posetransfer-train \
      build/bin/posetransfer-synth build/bin/posetransfer-meshtool /out/bin/ \
 && deploy/runtime-packages.sh /out/bin/* > /out/runtime-packages.txt

FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update -qq \
 && xargs -a /tmp/runtime-packages.txt apt-get install -y -qq --no-install-recommends >/dev/null \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --user-group --home-dir /nonexistent --shell /usr/sbin/nologin \
      posetransfer \
 && mkdir -p /work && chown posetransfer:posetransfer /work
COPY --from=build /out/bin/ /usr/local/bin/
# The shipped models; a volume mounted at /models (seeded with them) takes more versions,
# which the server loads while it serves (the trainer, as the same user, publishes there).
# /work is scratch space for the trainer's data and checkpoints.
COPY --chown=posetransfer:posetransfer models/ /models/
VOLUME /models
USER posetransfer:posetransfer
# gRPC, Prometheus /metrics.
EXPOSE 50051 9090
HEALTHCHECK --interval=10s --timeout=5s --start-period=120s --retries=3 \
  CMD ["posetransfer", "health", "--deadline", "3"]
# SIGTERM: stop accepting calls, finish in-flight ones for up to --drain_seconds, exit 0.
STOPSIGNAL SIGTERM
ENTRYPOINT ["posetransfer-server"]
CMD ["--address=0.0.0.0:50051", "--allow_insecure", "--metrics_address=0.0.0.0:9090", \
     "--model_root=/models", "--default_model=humanoid", "--drain_seconds=25"]
