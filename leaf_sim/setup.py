import os
from glob import glob

from setuptools import find_packages, setup

package_name = "leaf_sim"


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
    description="The mechanical model of Meder, Naselli and Mazzolai 2022 (petioles as large-deflection beams, rigid laminae, wind, contact) and its ROS 2 nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "heartbeat = leaf_common.node.heartbeat:main",
            "sim_node = leaf_sim.sim_node:main",
            "sweep = leaf_sim.sweep_cli:main",
            "damage_check = leaf_sim.damage_cli:main",
            "drop_test = leaf_sim.drop_cli:main",
            "reproduce_paper = leaf_sim.reproduce:main",
            "experiment_scan = leaf_sim.experiment_scan_cli:main",
        ],
    },
)
