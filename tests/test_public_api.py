"""The public API surface: every subpackage re-exports its names with an explicit __all__,
and the names SPEC makes normative exist where SPEC says."""

import importlib

import pytest

import fawkes.errors

PACKAGES = [
    "fawkes.clock",
    "fawkes.interface",
    "fawkes.interface.binding",
    "fawkes.interface.state",
    "fawkes.interfaces",
    "fawkes.blackboard",
    "fawkes.blackboard.core",
    "fawkes.blackboard.shm",
    "fawkes.core",
    "fawkes.config",
    "fawkes.logging",
    "fawkes.aspect",
    "fawkes.mainloop",
    "fawkes.plugin",
    "fawkes.isolation",
    "fawkes.testing",
    "fawkes.control",
    "fawkes.netcomm",
    "fawkes.net",
    "fawkes.webview",
    "fawkes.tf",
    "fawkes.skiller",
    "fawkes.plugins.ros2",
]


@pytest.mark.parametrize("name", PACKAGES)
def test_package_all_is_explicit_and_importable(name: str) -> None:
    mod = importlib.import_module(name)
    exported = getattr(mod, "__all__", None)
    assert isinstance(exported, list) and exported, f"{name} has no __all__"
    assert len(exported) == len(set(exported)), f"{name}.__all__ has duplicates"
    for attr in exported:
        assert not attr.startswith("_"), f"{name} exports private name {attr}"
        assert hasattr(mod, attr), f"{name}.__all__ names missing {attr}"


SPEC_NAMES = {
    "fawkes": ["Application"],
    "fawkes.interface": ["Interface", "Message", "load_xml", "registry", "FieldInfo"],
    "fawkes.interface.registry": ["register", "add_path"],
    "fawkes.blackboard": [
        "LocalBlackBoard",
        "BlackBoardInterfaceListener",
        "BlackBoardInterfaceObserver",
        "InterfaceInfo",
        "BBIL_FLAG_DATA",
        "BBIL_FLAG_MESSAGES",
        "BBIL_FLAG_READER",
        "BBIL_FLAG_WRITER",
        "BBIL_FLAG_ALL",
        "SharedMemoryBlackBoard",
        "SharedMemoryHost",
    ],
    "fawkes.core": ["Thread", "OpMode", "SyncPointManager", "Service", "ServiceStatistics"],
    "fawkes.mainloop": ["WakeupHook", "AbandonedThread"],
    "fawkes.isolation": ["IsolationManager", "ProxyThread", "HookProxyThread", "check_aspects"],
    "fawkes.clock": ["Time"],
    "fawkes.config": ["Configuration", "ConfigReader"],
    "fawkes.plugin": ["Plugin", "PluginManager", "PluginInfo", "check_plugin_name"],
    "fawkes.aspect": [
        "BlackBoardAspect",
        "BlockedTimingAspect",
        "ConfigurableAspect",
        "LoggingAspect",
        "ClockAspect",
        "TimeSourceAspect",
        "MainLoopAspect",
        "PluginDirectorAspect",
        "ThreadProducerAspect",
        "VisionMasterAspect",
        "VisionAspect",
        "AspectProviderAspect",
        "SyncPointManagerAspect",
        "SyncPointAspect",
        "WebviewAspect",
        "TransformAspect",
    ],
    "fawkes.tf": [
        "Transformer",
        "TransformPublisher",
        "TransformListener",
        "StampedTransform",
        "Transform",
        "static_transforms_from_config",
    ],
    "fawkes.netcomm": ["FawkesNetworkClient", "FawkesRemoteBlackBoard"],
    "fawkes.net": [
        "RemoteBlackBoard",
        "ZenohControlClient",
        "NetworkHub",
        "local_endpoint",
        "parse_remote",
        "list_instances",
    ],
}


@pytest.mark.parametrize("module,names", sorted(SPEC_NAMES.items()))
def test_spec_names_exist(module: str, names: list[str]) -> None:
    mod = importlib.import_module(module)
    for n in names:
        assert hasattr(mod, n), f"{module}.{n} is named by SPEC but missing"


def test_error_tree_is_rooted_and_complete() -> None:
    expected = {
        "InterfaceError": [
            "InterfaceDefinitionError",
            "InterfaceNotFoundError",
            "InterfaceVersionMismatchError",
            "InterfaceWriteDeniedError",
            "InterfaceInvalidError",
            "MessageEnqueueError",
            "InvalidMessageError",
            "MessageAlreadyQueuedError",
            "UnknownTypeError",
        ],
        "BlackBoardError": [
            "WriterActiveError",
            "NoWritingInstanceError",
            "BlackBoardOutOfMemoryError",
        ],
        "ThreadError": [
            "CannotInitializeThreadError",
            "CannotFinalizeThreadError",
            "AspectNotInitializedError",
            "DependencyViolationError",
        ],
        "SyncPointError": [],
        "PluginError": ["PluginNotFoundError", "PluginLoadError", "PluginUnloadError"],
        "ConfigError": [
            "ConfigEntryNotFoundError",
            "ConfigTypeMismatchError",
            "ConfigValueError",
        ],
        "NetworkError": ["AccessDeniedError"],
        "TransformError": ["UnknownFrameError", "ConnectivityError", "ExtrapolationError"],
        "SkillError": ["SkillDefinitionError", "SkillStringError"],
    }
    root = fawkes.errors.FawkesError
    for branch, leaves in expected.items():
        b = getattr(fawkes.errors, branch)
        assert issubclass(b, root)
        for leaf in leaves:
            assert issubclass(getattr(fawkes.errors, leaf), b), leaf
    assert issubclass(fawkes.errors.ConfigEntryNotFoundError, KeyError)
    assert issubclass(fawkes.errors.ConfigTypeMismatchError, TypeError)
    assert issubclass(fawkes.errors.ConfigValueError, ValueError)
    assert issubclass(fawkes.errors.NetworkError, ConnectionError)
    assert issubclass(fawkes.errors.AspectNotInitializedError, AttributeError)
    assert issubclass(fawkes.errors.ApplicationStateError, RuntimeError)
    for name in fawkes.errors.__all__:
        assert issubclass(getattr(fawkes.errors, name), root)


def test_config_reader_is_the_read_side_of_configuration() -> None:
    """ConfigReader is a Protocol every Configuration satisfies (checked method by method)."""
    from typing import Protocol

    from fawkes.config import ConfigReader, Configuration

    assert issubclass(ConfigReader, Protocol)  # type: ignore[arg-type]
    wanted = {n for n in vars(ConfigReader) if not n.startswith("_")}
    assert {"get_value", "get_float", "get_strings", "search", "origin", "exists"} <= wanted
    for name in wanted:
        assert callable(getattr(Configuration, name)), name


def test_layering_protocols_are_public() -> None:
    """The protocols that keep lower rooms from importing higher ones are public API."""
    import fawkes._names as names
    import fawkes.control as control
    from fawkes.aspect.network import NetworkPresence

    assert "ControlTarget" in control.__all__ and NetworkPresence.__name__ == "NetworkPresence"
    assert control.check_instance_name is names.check_instance_name
    assert control.host_name is names.host_name
