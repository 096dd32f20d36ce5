"""The OpenAPI 3 description of the web view's REST API (``GET /api/openapi.json``)."""

from __future__ import annotations

from typing import Any

__all__ = ["openapi_spec"]

_ERROR = {"$ref": "#/components/schemas/Error"}
_AUTH: list[dict[str, list[str]]] = [{"bearerAuth": []}]


def _json(schema: dict[str, Any], description: str = "OK") -> dict[str, Any]:
    return {"description": description, "content": {"application/json": {"schema": schema}}}


def _errors(*codes: int) -> dict[str, object]:
    text = {
        400: "Bad input (the error names the field or value)",
        401: "No bearer token",
        403: "Wrong token",
        404: "Not found",
        409: "Refused (no writer, plugin load/unload failure, protected plugin)",
    }
    return {str(c): _json(_ERROR, text[c]) for c in codes}


def _param(name: str, where: str = "path", description: str = "") -> dict[str, object]:
    return {
        "name": name,
        "in": where,
        "required": where == "path",
        "schema": {"type": "string"},
        "description": description,
    }


_IFACE_PARAMS = [
    _param("type", description="Interface type, e.g. Position3DInterface"),
    _param("id", description="Interface id, e.g. Pose (may contain '/')"),
]

_SCHEMAS: dict[str, object] = {
    "Error": {
        "type": "object",
        "required": ["error", "status"],
        "properties": {
            "error": {"type": "string"},
            "status": {"type": "integer"},
            "field": {"type": "string", "description": "The offending field, if any"},
        },
    },
    "InterfaceInfo": {
        "type": "object",
        "properties": {
            "uid": {"type": "string"},
            "type": {"type": "string"},
            "id": {"type": "string"},
            "hash": {"type": "string", "description": "32 hex digits"},
            "writer": {"type": "string"},
            "has_writer": {"type": "boolean"},
            "readers": {"type": "array", "items": {"type": "string"}},
            "num_readers": {"type": "integer"},
            "timestamp": {"type": "number", "description": "seconds"},
            "mem_serial": {"type": "integer"},
        },
    },
    "InterfaceData": {
        "type": "object",
        "description": "Field name to value (enums as item names, arrays as lists)",
        "additionalProperties": True,
    },
    "Plugin": {
        "type": "object",
        "properties": {
            "name": {"type": "string"},
            "description": {"type": "string"},
            "loaded": {"type": "boolean"},
            "state": {
                "type": "string",
                "enum": ["loaded", "partial", "unloaded"],
                "description": "a meta plugin's is derived from its members (partial: some)",
            },
            "meta": {"type": "boolean"},
            "members": {
                "type": "array",
                "description": "meta plugins only: each member and whether it is loaded",
                "items": {
                    "type": "object",
                    "properties": {"name": {"type": "string"}, "loaded": {"type": "boolean"}},
                },
            },
            "threads": {"type": "array", "items": {"type": "string"}},
            "last_failure": {"type": "string", "nullable": True},
            "protected": {"type": "boolean"},
        },
    },
    "ConfigEntry": {
        "type": "object",
        "properties": {
            "path": {"type": "string"},
            "type": {"type": "string", "description": "int, uint, float, bool, string, or T[]"},
            "value": {},
            "is_default": {"type": "boolean"},
        },
    },
    "LogRecord": {
        "type": "object",
        "properties": {
            "time": {"type": "number"},
            "sec": {"type": "integer"},
            "usec": {"type": "integer"},
            "level": {"type": "string", "enum": ["DEBUG", "INFO", "WARN", "ERROR"]},
            "component": {"type": "string"},
            "message": {"type": "string"},
            "exception": {"type": "string", "nullable": True},
        },
    },
}


def openapi_spec(extra_paths: list[tuple[str, list[str]]] | None = None) -> dict[str, object]:
    """The OpenAPI 3.0 document; ``extra_paths`` lists routes other plugins added."""
    ref = {name: {"$ref": f"#/components/schemas/{name}"} for name in _SCHEMAS}
    base = "/api/blackboard/interfaces/{type}/{id}"
    paths: dict[str, Any] = {
        "/api/blackboard/interfaces": {
            "get": {
                "summary": "List every interface on the blackboard",
                "parameters": [
                    _param("type", "query", "glob over type names"),
                    _param("id", "query", "glob over ids"),
                ],
                "responses": {"200": _json({"type": "array", "items": ref["InterfaceInfo"]})},
            }
        },
        base: {
            "get": {
                "summary": "Info, fields, message types and data of one interface",
                "parameters": _IFACE_PARAMS,
                "responses": {"200": _json({"type": "object"}), **_errors(400, 404)},
            }
        },
        base + "/data": {
            "get": {
                "summary": "Current data of one interface",
                "parameters": _IFACE_PARAMS,
                "responses": {"200": _json(ref["InterfaceData"]), **_errors(400, 404)},
            }
        },
        base + "/messages/{message_type}": {
            "post": {
                "summary": "Send a message to the interface's writer",
                "security": _AUTH,
                "parameters": [
                    *_IFACE_PARAMS,
                    _param("message_type", description="e.g. CartesianGotoMessage"),
                ],
                "requestBody": {
                    "content": {
                        "application/json": {
                            "schema": {"type": "object", "additionalProperties": True}
                        }
                    }
                },
                "responses": {
                    "200": _json(
                        {
                            "type": "object",
                            "properties": {
                                "msgid": {"type": "integer"},
                                "uid": {"type": "string"},
                                "message_type": {"type": "string"},
                            },
                        }
                    ),
                    **_errors(400, 401, 403, 404, 409),
                },
            }
        },
        "/api/plugins": {
            "get": {
                "summary": "Every plugin, loaded or not",
                "responses": {"200": _json({"type": "array", "items": ref["Plugin"]})},
            }
        },
        "/api/plugins/{name}": {
            "put": {
                "summary": "Load or unload a plugin",
                "security": _AUTH,
                "parameters": [_param("name")],
                "requestBody": {
                    "content": {
                        "application/json": {
                            "schema": {
                                "type": "object",
                                "required": ["desired_state"],
                                "properties": {
                                    "desired_state": {
                                        "type": "string",
                                        "enum": ["loaded", "unloaded"],
                                    }
                                },
                            }
                        }
                    }
                },
                "responses": {
                    "200": _json({"type": "object"}),
                    **_errors(400, 401, 403, 404, 409),
                },
            }
        },
        "/api/plugins/{name}/reload": {
            "post": {
                "summary": "Unload, re-import and load a plugin",
                "security": _AUTH,
                "parameters": [_param("name")],
                "responses": {
                    "200": _json({"type": "object"}),
                    **_errors(401, 403, 404, 409),
                },
            }
        },
        "/api/config": {
            "get": {
                "summary": "Every configuration entry",
                "parameters": [_param("prefix", "query", "path prefix, e.g. /fawkes")],
                "responses": {"200": _json({"type": "array", "items": ref["ConfigEntry"]})},
            }
        },
        "/api/config/{path}": {
            "get": {
                "summary": "One entry, or the entries below a path",
                "parameters": [_param("path", description="without the leading '/'")],
                "responses": {"200": _json(ref["ConfigEntry"]), **_errors(400, 404)},
            },
            "put": {
                "summary": "Set a host value (type-checked against the entry's type)",
                "security": _AUTH,
                "parameters": [_param("path")],
                "requestBody": {
                    "content": {
                        "application/json": {
                            "schema": {
                                "type": "object",
                                "properties": {
                                    "value": {},
                                    "text": {"type": "string"},
                                    "type": {"type": "string"},
                                },
                            }
                        }
                    }
                },
                "responses": {
                    "200": _json(ref["ConfigEntry"]),
                    **_errors(400, 401, 403),
                },
            },
            "delete": {
                "summary": "Erase the host value (the default shows again)",
                "security": _AUTH,
                "parameters": [_param("path")],
                "responses": {"200": _json({"type": "object"}), **_errors(400, 401, 403)},
            },
        },
        "/api/log": {
            "get": {
                "summary": "Cached log records, newest first",
                "parameters": [
                    _param("level", "query", "debug, info, warn or error"),
                    _param("n", "query", "at most this many (1-10000, default 200)"),
                ],
                "responses": {
                    "200": _json({"type": "array", "items": ref["LogRecord"]}),
                    **_errors(400),
                },
            }
        },
        "/api/stats": {
            "get": {
                "summary": "Main loop, blackboard, plugin and thread statistics",
                "responses": {"200": _json({"type": "object"}), **_errors(404)},
            }
        },
        "/api/webview": {
            "get": {
                "summary": "Pages other plugins added, and the robot view's interfaces",
                "responses": {"200": _json({"type": "object"})},
            }
        },
        "/api/openapi.json": {
            "get": {
                "summary": "This description",
                "responses": {"200": _json({"type": "object"})},
            }
        },
        "/api/ws": {
            "get": {
                "summary": "The WebSocket of live data (interface data, log, statistics)",
                "description": (
                    "A WebSocket handshake: send JSON subscription requests and receive "
                    "the subscribed streams. OpenAPI 3.0 cannot describe the frames; "
                    "the web view's own page is the reference client."
                ),
                "responses": {
                    "101": {"description": "Switching Protocols (the WebSocket is open)"},
                    "403": {"description": "Refused: Host or Origin is not the web view's"},
                },
            }
        },
    }
    for path, methods in extra_paths or []:
        entry = paths.setdefault(path, {})
        for method in methods:
            entry.setdefault(
                method.lower(),
                {
                    "summary": "Added by a plugin through WebviewAspect",
                    "responses": {"200": {"description": "OK"}},
                },
            )
    return {
        "openapi": "3.0.3",
        "info": {
            "title": "fawkes-py web view",
            "version": "1",
            "description": (
                "REST API of the fawkes-py web view, shaped like Fawkes' webview. Mutating "
                "requests need 'Authorization: Bearer <token>' (in the URL printed at "
                "start-up; 'fawkes webview token' shows it). Live data streams over the "
                "WebSocket /api/ws. Requests must name the web view's own address in Host "
                "(or one of /webview/allowed_hosts) and carry no Origin of another site."
            ),
        },
        "paths": paths,
        "components": {
            "schemas": _SCHEMAS,
            "securitySchemes": {"bearerAuth": {"type": "http", "scheme": "bearer"}},
        },
    }
