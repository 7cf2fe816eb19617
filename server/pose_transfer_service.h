// The gRPC face of the server (callback API): thin handlers that admit the call
// (draining -> UNAVAILABLE, full queue -> RESOURCE_EXHAUSTED), run the RequestHandler
// on a worker, convert the status in one place, and record one log line and the
// metrics of every call.
#ifndef POSETRANSFER_SERVER_POSE_TRANSFER_SERVICE_H_
#define POSETRANSFER_SERVER_POSE_TRANSFER_SERVICE_H_

#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "posetransfer/v1/posetransfer.grpc.pb.h"
#include "server/metrics.h"
#include "server/request_handler.h"
#include "server/work_queue.h"

namespace posetransfer::server {

class PoseTransferService final : public v1::PoseTransfer::CallbackService {
 public:
  /// IMPORTANT: everything passed in must outlive the service and the gRPC server.
  PoseTransferService(const RequestHandler& handler, WorkQueue& queue, MetricsRegistry& metrics,
                      bool log_requests);

  grpc::ServerUnaryReactor* Transfer(grpc::CallbackServerContext* context,
                                     const v1::TransferRequest* request,
                                     v1::TransferResponse* response) override;
  grpc::ServerWriteReactor<v1::TransferMotionFrame>* TransferMotion(
      grpc::CallbackServerContext* context, const v1::TransferMotionRequest* request) override;
  grpc::ServerUnaryReactor* Analyze(grpc::CallbackServerContext* context,
                                    const v1::AnalyzeRequest* request,
                                    v1::AnalyzeResponse* response) override;
  grpc::ServerUnaryReactor* ListModels(grpc::CallbackServerContext* context,
                                       const v1::ListModelsRequest* request,
                                       v1::ListModelsResponse* response) override;
  grpc::ServerUnaryReactor* GetModelStatus(grpc::CallbackServerContext* context,
                                           const v1::GetModelStatusRequest* request,
                                           v1::ModelStatus* response) override;

  /// From now on new calls get UNAVAILABLE; calls already admitted go on.
  void StartDraining();
  /// Waits until no admitted call is left or `deadline`; false on timeout.
  bool WaitForCalls(absl::Time deadline);
  int in_flight() const;

 private:
  // What a call's log line and metrics need: filled while it runs, ended in its reactor's
  // OnDone, when gRPC has sent the answer, so a drain waits until clients have theirs.
  struct CallRecord {
    const char* rpc;
    std::string peer;
    absl::Time start = absl::Now();
    bool admitted = false;
    absl::Status status;
    std::string detail;
  };
  class UnaryReactor;
  class MotionReactor;
  // Admits a call (sets call.admitted); false while draining.
  bool Begin(CallRecord& call);
  // Logs and counts a finished call, and releases it if it was admitted.
  void End(const CallRecord& call);
  template <typename Work>
  grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* context, const char* rpc,
                                  bool on_worker, Work work);

  const RequestHandler& handler_;
  WorkQueue& queue_;
  MetricsRegistry& metrics_;
  const bool log_requests_;
  mutable absl::Mutex mu_;
  int in_flight_ ABSL_GUARDED_BY(mu_) = 0;
  bool draining_ ABSL_GUARDED_BY(mu_) = false;
};

/// DeadlineExceeded / Cancelled once the call behind `context` is over for the client.
CallControl ControlOf(grpc::CallbackServerContext* context);

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_POSE_TRANSFER_SERVICE_H_
