// GET /metrics over plain HTTP (cpp-httplib) for Prometheus scrapes.
#ifndef POSETRANSFER_SERVER_METRICS_HTTP_H_
#define POSETRANSFER_SERVER_METRICS_HTTP_H_

#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "server/metrics.h"

namespace httplib {
class Server;
}

namespace posetransfer::server {

class MetricsHttpServer {
 public:
  /// Listens on `address` ("host:port", port 0 = any free port) and serves
  /// registry.Render() at /metrics. InvalidArgument for a bad address, Unavailable
  /// when the port cannot be bound. IMPORTANT: `registry` must outlive the server.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(const std::string& address,
                                                                   const MetricsRegistry& registry);
  ~MetricsHttpServer();
  int port() const { return port_; }

 private:
  MetricsHttpServer();
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_METRICS_HTTP_H_
