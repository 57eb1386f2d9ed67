from setuptools import find_packages, setup

package_name = "leaf_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Leafwind developers",
    maintainer_email="dev@leafwind.org",
    description=(
        "What every Leafwind package shares: the one node layer (run_node, parameter "
        "table, diagnostics, QoS profiles, topic names, heartbeat) and the physics "
        "cores several packages use (contact-mode TENG)."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "heartbeat = leaf_common.node.heartbeat:main",
        ]
    },
)
