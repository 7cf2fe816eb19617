// TLS, mutual TLS, plaintext rules and bearer tokens of posetransfer-server: every
// refusal (no token, wrong token, no / expired / foreign client certificate, plaintext
// to a TLS port, plaintext off loopback) and the calls that must still work.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "pipeline/common/file_io.h"
#include "posetransfer/v1/posetransfer.grpc.pb.h"
#include "server/pose_transfer_server.h"
#include "server/token_authenticator.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/temp_paths.h"
#include "tests/testing/test_models.h"

namespace posetransfer::server {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr char kToken[] = "first-token-0123456789abcdef";
constexpr char kOtherToken[] = "second-token-0123456789abcdef";

std::string CertDir() {
  static const std::string* dir = [] {
    auto* d = new std::string(testing::ProcessTempPath("certs"));
    const std::string command =
        absl::StrCat(POSETRANSFER_SOURCE_DIR, "/tests/testing/make_test_certs.sh ", *d);
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return d;
  }();
  return *dir;
}

std::string Pem(const std::string& name) {
  return *pipeline::ReadFileBytes(CertDir() + "/" + name, 1 << 20);
}

void WriteFile(const std::string& path, const std::string& text) {
  ASSERT_THAT(pipeline::WriteFileAtomically(path, text), testing::IsOk());
}

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = testing::TestTempPath("security");
    fs::remove_all(root_);
    ASSERT_TRUE(testing::PublishTinyModel(root_ + "/models", "humanoid").ok());
    tokens_ = root_ + "/tokens.txt";
    WriteFile(tokens_, absl::StrCat("# callers\n", kToken, "\n\n"));
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(root_);
  }

  ServerOptions Options() const {
    ServerOptions o;
    o.address = "127.0.0.1:0";
    o.model_root = root_ + "/models";
    o.log_requests = false;
    o.torch_threads = 1;
    return o;
  }
  ServerOptions TlsOptions() const {
    ServerOptions o = Options();
    o.security.tls_cert_file = CertDir() + "/server.pem";
    o.security.tls_key_file = CertDir() + "/server.key";
    return o;
  }

  void Start(const ServerOptions& o) {
    auto server = PoseTransferServer::Start(o);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }

  std::string Target() const { return absl::StrCat("127.0.0.1:", server_->port()); }

  static std::shared_ptr<grpc::ChannelCredentials> Tls(const std::string& client = "") {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = Pem("ca.pem");
    if (!client.empty()) {
      ssl.pem_cert_chain = Pem(client + ".pem");
      ssl.pem_private_key = Pem(client + ".key");
    }
    return grpc::SslCredentials(ssl);
  }

  // ListModels over `credentials`, with `token` as the bearer token when not empty.
  grpc::Status ListModels(std::shared_ptr<grpc::ChannelCredentials> credentials,
                          const std::string& token = "") {
    auto stub = v1::PoseTransfer::NewStub(grpc::CreateChannel(Target(), credentials));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
    v1::ListModelsResponse response;
    return stub->ListModels(&context, {}, &response);
  }

  grpc::Status Health(std::shared_ptr<grpc::ChannelCredentials> credentials) {
    auto stub = grpc::health::v1::Health::NewStub(grpc::CreateChannel(Target(), credentials));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    return stub->Check(&context, request, &response);
  }

  std::string root_, tokens_;
  std::unique_ptr<PoseTransferServer> server_;
};

TEST_F(SecurityTest, PlaintextIsRefusedOffLoopbackUnlessAllowed) {
  ServerOptions o = Options();
  o.address = "0.0.0.0:0";
  EXPECT_THAT(PoseTransferServer::Start(o).status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("--allow_insecure")));
  o.security.allow_insecure = true;
  o.auth_tokens_file = tokens_;
  EXPECT_THAT(PoseTransferServer::Start(o).status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("readable")));
  o.auth_tokens_file.clear();
  Start(o);
  EXPECT_TRUE(ListModels(grpc::InsecureChannelCredentials()).ok());
}

TEST_F(SecurityTest, BadTlsSettingsAreRefused) {
  ServerOptions o = Options();
  o.security.tls_cert_file = CertDir() + "/server.pem";
  EXPECT_THAT(PoseTransferServer::Start(o).status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("go together")));
  o.security.tls_key_file = root_ + "/missing.key";
  EXPECT_THAT(PoseTransferServer::Start(o).status(), testing::StatusIs(absl::StatusCode::kNotFound));
  o = Options();
  o.security.tls_client_ca_file = CertDir() + "/ca.pem";
  EXPECT_THAT(PoseTransferServer::Start(o).status(), testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST_F(SecurityTest, TlsServesTlsClientsAndRefusesPlaintext) {
  Start(TlsOptions());
  EXPECT_TRUE(ListModels(Tls()).ok());
  const grpc::Status plaintext = ListModels(grpc::InsecureChannelCredentials());
  EXPECT_EQ(plaintext.error_code(), grpc::UNAVAILABLE) << plaintext.error_message();
}

TEST_F(SecurityTest, MutualTlsRequiresAValidClientCertificate) {
  ServerOptions o = TlsOptions();
  o.security.tls_client_ca_file = CertDir() + "/ca.pem";
  Start(o);
  EXPECT_TRUE(ListModels(Tls("client")).ok());
  for (const std::string refused : {"", "expired", "stranger"}) {
    const grpc::Status s = ListModels(Tls(refused));
    EXPECT_EQ(s.error_code(), grpc::UNAVAILABLE) << "client certificate '" << refused << "': " << s.error_message();
  }
}

TEST_F(SecurityTest, TokensAreRequiredAndTheFileIsReloaded) {
  ServerOptions o = TlsOptions();
  o.auth_tokens_file = tokens_;
  Start(o);
  EXPECT_EQ(ListModels(Tls()).error_code(), grpc::UNAUTHENTICATED);
  const grpc::Status wrong = ListModels(Tls(), kOtherToken);
  EXPECT_EQ(wrong.error_code(), grpc::UNAUTHENTICATED);
  EXPECT_THAT(wrong.error_message(), HasSubstr("bearer token"));
  EXPECT_TRUE(ListModels(Tls(), kToken).ok());
  EXPECT_TRUE(Health(Tls()).ok()) << "health is public by default";

  // Replace the file: the new token works and the old one stops working.
  WriteFile(tokens_, absl::StrCat(kOtherToken, "\n"));
  bool reloaded = false;
  for (int i = 0; i < 100 && !reloaded; ++i) {
    reloaded = ListModels(Tls(), kOtherToken).ok();
    if (!reloaded) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(reloaded);
  EXPECT_EQ(ListModels(Tls(), kToken).error_code(), grpc::UNAUTHENTICATED);
}

TEST_F(SecurityTest, TokensWorkOverLoopbackPlaintextAndHealthCanBePrivate) {
  ServerOptions o = Options();
  o.auth_tokens_file = tokens_;
  o.public_health = false;
  Start(o);
  EXPECT_EQ(ListModels(grpc::InsecureChannelCredentials()).error_code(), grpc::UNAUTHENTICATED);
  EXPECT_TRUE(ListModels(grpc::InsecureChannelCredentials(), kToken).ok());
  EXPECT_EQ(Health(grpc::InsecureChannelCredentials()).error_code(), grpc::UNAUTHENTICATED);
}

// The processor itself: public prefixes, the consumed header, reload keeping old tokens.
TEST(TokenAuthenticator, ChecksTokensAndPublicMethods) {
  const std::string file = testing::ProcessTempPath("tokens");
  WriteFile(file, "short\n");
  EXPECT_THAT(TokenAuthenticator::Create({file}).status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("line 1")));
  WriteFile(file, "# none\n\n");
  EXPECT_THAT(TokenAuthenticator::Create({file}).status(), testing::StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(TokenAuthenticator::Create({file + ".missing"}).status(),
              testing::StatusIs(absl::StatusCode::kNotFound));

  WriteFile(file, absl::StrCat("  ", kToken, "  # the CI runner\n"));
  TokenAuthenticator::Options options{file, {"/grpc.reflection.v1alpha.ServerReflection/"}, absl::ZeroDuration()};
  PT_ASSERT_OK_AND_ASSIGN(std::shared_ptr<TokenAuthenticator> auth, TokenAuthenticator::Create(options));
  EXPECT_TRUE(auth->Accepts(kToken));
  EXPECT_FALSE(auth->Accepts(std::string(kToken) + "x"));
  EXPECT_FALSE(auth->Accepts(""));

  const auto process = [&](const std::string& path, const std::string& header) {
    grpc::AuthMetadataProcessor::InputMetadata in;
    const std::string path_key = ":path", auth_key = "authorization";
    in.emplace(grpc::string_ref(path_key), grpc::string_ref(path));
    if (!header.empty()) in.emplace(grpc::string_ref(auth_key), grpc::string_ref(header));
    grpc::AuthMetadataProcessor::OutputMetadata consumed, response;
    const grpc::Status s = auth->Process(in, nullptr, &consumed, &response);
    return std::make_pair(s.error_code(), consumed.count("authorization"));
  };
  const std::string reflection = "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo";
  EXPECT_EQ(process(reflection, "").first, grpc::OK);
  EXPECT_EQ(process("/posetransfer.v1.PoseTransfer/Transfer", "").first, grpc::UNAUTHENTICATED);
  EXPECT_EQ(process("/posetransfer.v1.PoseTransfer/Transfer", kToken).first, grpc::UNAUTHENTICATED)
      << "the Bearer scheme is required";
  EXPECT_EQ(process("/posetransfer.v1.PoseTransfer/Transfer", absl::StrCat("Bearer ", kToken)),
            std::make_pair(grpc::OK, size_t{1}));

  // A broken rewrite keeps the tokens that worked.
  WriteFile(file, "tiny\n");
  EXPECT_TRUE(auth->Accepts(kToken));
  fs::remove(file);
}

}  // namespace
}  // namespace posetransfer::server
