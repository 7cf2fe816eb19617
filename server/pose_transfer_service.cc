#include "server/pose_transfer_service.h"

#include <chrono>
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "server/status_conversion.h"

namespace posetransfer::server {
namespace {

std::string CodeName(absl::StatusCode code) {
  // gRPC's spelling (OK, INVALID_ARGUMENT, ...), shared by absl.
  std::string name = absl::StatusCodeToString(code);
  for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (char& c : name) c = c == ' ' ? '_' : c;
  return name;
}

absl::Status Draining() {
  return absl::UnavailableError("the server is shutting down; retry on another replica");
}

absl::Status Busy() {
  return absl::ResourceExhaustedError("the server's request queue is full; retry with backoff");
}

std::string ModelDetail(const v1::ModelVersionId& id) {
  return id.name().empty() ? "" : absl::StrCat(" model=", id.name(), "/", id.version());
}

}  // namespace

CallControl ControlOf(grpc::CallbackServerContext* context) {
  return {[context]() -> absl::Status {
    const bool late = context->deadline() <= std::chrono::system_clock::now();
    if (late) return absl::DeadlineExceededError("the call's deadline passed");
    if (context->IsCancelled()) return absl::CancelledError("the client cancelled the call");
    return absl::OkStatus();
  }};
}

PoseTransferService::PoseTransferService(const RequestHandler& handler, WorkQueue& queue,
                                         MetricsRegistry& metrics, bool log_requests)
    : handler_(handler), queue_(queue), metrics_(metrics), log_requests_(log_requests) {}

bool PoseTransferService::Begin(CallRecord& call) {
  absl::MutexLock lock(&mu_);
  if (draining_) return false;
  call.admitted = true;
  ++in_flight_;
  metrics_.Set("posetransfer_in_flight_requests", {}, in_flight_);
  return true;
}

void PoseTransferService::End(const CallRecord& call) {
  const double seconds = absl::ToDoubleSeconds(absl::Now() - call.start);
  const std::string code = CodeName(call.status.code());
  metrics_.Increment("posetransfer_requests_total", {{"rpc", call.rpc}, {"code", code}});
  if (!call.admitted) return;
  metrics_.Observe("posetransfer_request_seconds", {{"rpc", call.rpc}}, seconds);
  if (log_requests_) {
    std::string line = absl::StrFormat("rpc=%s peer=%s%s code=%s ms=%.1f", call.rpc, call.peer,
                                       call.detail, code, seconds * 1e3);
    if (!call.status.ok()) absl::StrAppend(&line, " error=\"", call.status.message(), "\"");
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  absl::MutexLock lock(&mu_);
  --in_flight_;
  metrics_.Set("posetransfer_in_flight_requests", {}, in_flight_);
}

void PoseTransferService::StartDraining() {
  absl::MutexLock lock(&mu_);
  draining_ = true;
}

bool PoseTransferService::WaitForCalls(absl::Time deadline) {
  absl::MutexLock lock(&mu_);
  auto idle = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return in_flight_ == 0; };
  return mu_.AwaitWithDeadline(absl::Condition(&idle), deadline);
}

int PoseTransferService::in_flight() const {
  absl::MutexLock lock(&mu_);
  return in_flight_;
}


// One unary call; deletes itself when gRPC is done with it.
class PoseTransferService::UnaryReactor final : public grpc::ServerUnaryReactor {
 public:
  UnaryReactor(PoseTransferService* service, grpc::CallbackServerContext* context, const char* rpc)
      : service_(service), call_{rpc, context->peer()} {}

  CallRecord& call() { return call_; }
  // Sends `status` (the response message was filled by the work).
  void Answer(absl::Status status) {
    call_.status = std::move(status);
    Finish(ToGrpcStatus(call_.status));
  }
  void OnDone() override {
    service_->End(call_);
    delete this;
  }

 private:
  PoseTransferService* const service_;
  CallRecord call_;
};

template <typename Work>
grpc::ServerUnaryReactor* PoseTransferService::Unary(grpc::CallbackServerContext* context,
                                                     const char* rpc, bool on_worker, Work work) {
  auto* reactor = new UnaryReactor(this, context, rpc);
  if (!Begin(reactor->call())) {
    reactor->Answer(Draining());
    return reactor;
  }
  auto run = [reactor, context, work] {
    reactor->Answer(work(ControlOf(context), reactor->call().detail));
  };
  if (!on_worker) {
    run();
  } else if (!queue_.TrySubmit(run)) {
    reactor->Answer(Busy());
  }
  return reactor;
}

grpc::ServerUnaryReactor* PoseTransferService::Transfer(grpc::CallbackServerContext* context,
                                                        const v1::TransferRequest* request,
                                                        v1::TransferResponse* response) {
  return Unary(context, "Transfer", true, [this, request, response](const CallControl& call,
                                                                    std::string& detail) {
    const absl::Status s = handler_.Transfer(*request, *response, call);
    detail = ModelDetail(response->model());
    return s;
  });
}

grpc::ServerUnaryReactor* PoseTransferService::Analyze(grpc::CallbackServerContext* context,
                                                       const v1::AnalyzeRequest* request,
                                                       v1::AnalyzeResponse* response) {
  return Unary(context, "Analyze", true, [this, request, response](const CallControl& call,
                                                                   std::string& detail) {
    const absl::Status s = handler_.Analyze(*request, *response, call);
    detail = ModelDetail(response->model());
    return s;
  });
}

grpc::ServerUnaryReactor* PoseTransferService::ListModels(grpc::CallbackServerContext* context,
                                                          const v1::ListModelsRequest* request,
                                                          v1::ListModelsResponse* response) {
  return Unary(context, "ListModels", false,
               [this, response](const CallControl&, std::string&) {
                 return handler_.ListModels(*response);
               });
}

grpc::ServerUnaryReactor* PoseTransferService::GetModelStatus(
    grpc::CallbackServerContext* context, const v1::GetModelStatusRequest* request,
    v1::ModelStatus* response) {
  return Unary(context, "GetModelStatus", false,
               [this, request, response](const CallControl&, std::string&) {
                 return handler_.GetModelStatus(*request, *response);
               });
}

// Streams one frame per target. The worker computes a frame, starts its write and waits
// for OnWriteDone before computing the next, so at most one frame is buffered.
class PoseTransferService::MotionReactor final
    : public grpc::ServerWriteReactor<v1::TransferMotionFrame> {
 public:
  MotionReactor(PoseTransferService* service, grpc::CallbackServerContext* context,
                const v1::TransferMotionRequest* request)
      : service_(service), context_(context), request_(request),
        call_{"TransferMotion", context->peer()} {
    if (!service_->Begin(call_)) {
      Answer(Draining());
    } else if (!service_->queue_.TrySubmit([this] { Run(); })) {
      Answer(Busy());
    }
  }

  void OnWriteDone(bool ok) override {
    absl::MutexLock lock(&mu_);
    writing_ = false;
    write_ok_ = ok;
  }
  void OnDone() override {
    service_->End(call_);
    delete this;
  }

 private:
  void Answer(absl::Status status) {
    call_.status = std::move(status);
    Finish(ToGrpcStatus(call_.status));
  }

  void Run() {
    int frames = 0;
    const absl::Status status = service_->handler_.TransferMotion(
        *request_, ControlOf(context_), [&](v1::TransferMotionFrame& frame) {
          if (call_.detail.empty()) call_.detail = ModelDetail(frame.model());
          {
            absl::MutexLock lock(&mu_);
            frame_ = std::move(frame);
            writing_ = true;
          }
          StartWrite(&frame_);
          absl::MutexLock lock(&mu_);
          mu_.Await(absl::Condition(
              +[](bool* writing) { return !*writing; }, &writing_));
          ++frames;
          return write_ok_;
        });
    absl::StrAppend(&call_.detail, " frames=", frames);
    Answer(status);
  }

  PoseTransferService* const service_;
  grpc::CallbackServerContext* const context_;
  const v1::TransferMotionRequest* const request_;
  CallRecord call_;
  absl::Mutex mu_;
  v1::TransferMotionFrame frame_;
  bool writing_ ABSL_GUARDED_BY(mu_) = false;
  bool write_ok_ ABSL_GUARDED_BY(mu_) = true;
};

grpc::ServerWriteReactor<v1::TransferMotionFrame>* PoseTransferService::TransferMotion(
    grpc::CallbackServerContext* context, const v1::TransferMotionRequest* request) {
  return new MotionReactor(this, context, request);
}

}  // namespace posetransfer::server
