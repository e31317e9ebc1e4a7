// The reactors of scn.collision.v1.CollisionService, one factory per RPC.
// Every method is served raw (gRPC hands over the request bytes) and parsed
// by the service itself, so a malformed message is answered with
// INVALID_ARGUMENT naming it, and a malformed message inside a StreamQuery
// is answered like any other failed request while the stream goes on.
#pragma once

#include <grpcpp/grpcpp.h>

#include "server/service_core.h"

namespace scn::service {

// UploadScene / UploadObject: parsed on the reactor, hashed and encoded on
// the upload pool.
grpc::ServerUnaryReactor* NewUploadReactor(Core* core, grpc::CallbackServerContext* ctx,
                                           bool scene, const grpc::ByteBuffer* req,
                                           grpc::ByteBuffer* resp);
// UploadSceneStream / UploadObjectStream: chunks appended on the reactor
// under the upload buffer budget, encoded on the upload pool.
grpc::ServerReadReactor<grpc::ByteBuffer>* NewUploadStreamReactor(
    Core* core, grpc::CallbackServerContext* ctx, bool scene, grpc::ByteBuffer* resp);
// Query: the batcher's worker that runs it finishes the RPC.
grpc::ServerUnaryReactor* NewQueryReactor(Core* core, grpc::CallbackServerContext* ctx,
                                          const grpc::ByteBuffer* req, grpc::ByteBuffer* resp);
grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* NewStreamQueryReactor(
    Core* core, grpc::CallbackServerContext* ctx);
// Release and GetServerInfo: cheap, answered on the reactor.
grpc::ServerUnaryReactor* NewReleaseReactor(Core* core, grpc::CallbackServerContext* ctx,
                                            const grpc::ByteBuffer* req, grpc::ByteBuffer* resp);
grpc::ServerUnaryReactor* NewServerInfoReactor(Core* core, grpc::CallbackServerContext* ctx,
                                               const grpc::ByteBuffer* req,
                                               grpc::ByteBuffer* resp);

}  // namespace scn::service
