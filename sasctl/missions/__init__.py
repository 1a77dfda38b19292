"""L4, the mission interface: `run --listen`'s HTTP API in front of the navigator loop.

`book.MissionBook` is the queue the navigator consumes as its instruction source; `listen`
serves it over HTTP (Starlette + uvicorn).
"""
