"""Many query requests in flight on one StreamQuery stream.

The server answers a stream's requests as its batcher finishes them,
possibly out of order, each echoing its request_id; a failed request gets a
response with status_code set and the stream goes on. Keeping several
requests in flight lets the server batch and compute while the client
serializes the next request and reads the previous answer.
"""

import queue
from typing import Any, Callable, Dict, Iterable, Iterator, Optional, Tuple

import grpc

from . import errors

_END = object()

# (key, request_id, request bytes): key is the caller's, handed back with the
# response.
Request = Tuple[Any, int, bytes]


def run(open_stream: Callable[[Iterator[bytes]], Any], requests: Iterable[Request],
        max_in_flight: int, recover: Optional[Callable[[errors.ScnError], bool]],
        method: str) -> Iterator[Tuple[Any, Any]]:
    """Sends `requests` with at most `max_in_flight` unanswered and yields
    (key, convert.Answer) in the order the answers arrive.

    A request answered NOT_FOUND is sent once more after `recover(error)`
    returns True (it uploads the lost clouds again); any other failed
    request raises its ScnError, which ends the stream.
    """
    outbox: "queue.Queue[Any]" = queue.Queue()

    def writer() -> Iterator[bytes]:
        # gRPC pulls this from its own thread; the caller's thread feeds it.
        while True:
            item = outbox.get()
            if item is _END:
                return
            yield item

    call = open_stream(writer())
    pending: Dict[int, Tuple[Any, bytes, bool]] = {}
    source = iter(requests)
    exhausted = False
    closed = False
    try:
        while True:
            while not exhausted and len(pending) < max_in_flight:
                nxt = next(source, None)
                if nxt is None:
                    exhausted = True
                    break
                key, request_id, data = nxt
                pending[request_id] = (key, data, False)
                outbox.put(data)
            if not pending:
                # Half-close and read the stream's final status, so a
                # finished stream ends OK rather than cancelled.
                outbox.put(_END)
                closed = True
                try:
                    for _ in call:
                        pass
                except grpc.RpcError as e:
                    raise errors.from_rpc_error(e, method) from None
                return
            try:
                response = next(call)
            except StopIteration:
                raise errors.make_error(grpc.StatusCode.INTERNAL,
                                        "the stream ended with %d requests unanswered"
                                        % len(pending), method) from None
            except grpc.RpcError as e:
                raise errors.from_rpc_error(e, method) from None
            message = response.message  # a convert.Answer
            entry = pending.pop(message.request_id, None)
            if entry is None:
                raise errors.make_error(grpc.StatusCode.INTERNAL,
                                        "answer to unknown request_id %d" % message.request_id,
                                        method)
            key, data, resent = entry
            if message.status_code != 0:
                error = errors.from_status_number(message.status_code,
                                                  message.status_message, method)
                # The writer stays open until every request is answered, so
                # a lost cloud's request can go out again on this stream.
                if (isinstance(error, errors.NotFoundError) and not resent and
                        recover is not None and recover(error)):
                    pending[message.request_id] = (key, data, True)
                    outbox.put(data)
                    continue
                raise error
            yield key, response
    finally:
        if not closed:
            outbox.put(_END)
            call.cancel()
