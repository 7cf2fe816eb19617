// The work behind each RPC, free of gRPC plumbing: decode and check the request, pick
// the model version, run the pipeline (with the source-analysis cache), encode the
// answer. Every failure is an absl::Status naming the request field at fault
// (status_conversion.h); the service turns it into a gRPC status in one place.
#ifndef POSETRANSFER_SERVER_REQUEST_HANDLER_H_
#define POSETRANSFER_SERVER_REQUEST_HANDLER_H_

#include <cstdint>
#include <functional>
#include <string>

#include "absl/status/status.h"
#include "posetransfer/v1/posetransfer.pb.h"
#include "server/analysis_cache.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/request_decoding.h"

namespace posetransfer::server {

/// What a handler may ask about its call while it works.
struct CallControl {
  /// Non-OK (DeadlineExceeded or Cancelled) once the client gave up; checked between
  /// stages so abandoned work stops early.
  std::function<absl::Status()> check;
};

class RequestHandler {
 public:
  /// IMPORTANT: `models`, `cache` and `metrics` must outlive the handler.
  RequestHandler(const ModelManager& models, AnalysisCache& cache, MetricsRegistry& metrics,
                 RequestLimits limits)
      : models_(models), cache_(cache), metrics_(metrics), limits_(limits) {}

  absl::Status Transfer(const v1::TransferRequest& request, v1::TransferResponse& response,
                        const CallControl& call) const;
  /// Calls `emit` once per target, in order; `emit` returns false when the client is
  /// gone (then Cancelled comes back).
  absl::Status TransferMotion(const v1::TransferMotionRequest& request, const CallControl& call,
                              const std::function<bool(v1::TransferMotionFrame&)>& emit) const;
  absl::Status Analyze(const v1::AnalyzeRequest& request, v1::AnalyzeResponse& response,
                       const CallControl& call) const;
  absl::Status ListModels(v1::ListModelsResponse& response) const;
  absl::Status GetModelStatus(const v1::GetModelStatusRequest& request,
                              v1::ModelStatus& response) const;

 private:
  const ModelManager& models_;
  AnalysisCache& cache_;
  MetricsRegistry& metrics_;
  const RequestLimits limits_;
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_REQUEST_HANDLER_H_
