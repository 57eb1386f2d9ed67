import os
from glob import glob

from setuptools import find_packages, setup

package_name = "leaf_lab"


def share(sub):
    """(install dir, files) for share/<pkg>/<sub>, if the folder exists."""
    files = [f for f in glob(os.path.join(sub, "*")) if os.path.isfile(f)]
    return [(os.path.join("share", package_name, sub), files)] if files else []


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={package_name: ["data/*.yaml", "data/*.json", "data/*.txt"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ]
    + share("launch")
    + share("config"),
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Leafwind developers",
    maintainer_email="dev@leafwind.org",
    description="Recorder, player, model-vs-measurement comparison, virtual rig, launch files and the ros2 command for wheel-only installs.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "heartbeat = leaf_common.node.heartbeat:main",
            "compare_node = leaf_lab.compare_node:main",
            "virtual_camera = leaf_lab.rig.virtual_camera_node:main",
            "analyze = leaf_lab.analyze:main",
            "live_view = leaf_lab.live_view:main",
        ],
    },
)
