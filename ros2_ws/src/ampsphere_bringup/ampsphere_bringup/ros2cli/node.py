"""``node list|info``: ros2 node's verbs."""

from . import graph
from .args import add_spin_time
from .core import absolute_node_name, format_names_and_types, is_hidden, ToolError


def add_parsers(sub):
    p = sub.add_parser('list', help='Output a list of available nodes')
    p.add_argument('-a', '--all', action='store_true', help='Display all nodes even hidden ones')
    p.add_argument('-c', '--count-nodes', action='store_true',
                   help='Only display the number of nodes discovered')
    add_spin_time(p)
    p.set_defaults(run=run_list)

    p = sub.add_parser('info', help='Output information about a node')
    p.add_argument('node_name', help='Node name to request information')
    p.add_argument('--include-hidden', action='store_true',
                   help='Display hidden topics, services, and actions as well')
    add_spin_time(p)
    p.set_defaults(run=run_info)


def run_list(args):
    with graph.cli_node() as node:
        names = graph.settled(lambda: graph.node_names(node, args.all), args.spin_time)
        if args.count_nodes:
            print(len(names))
        else:
            for name in names:
                print(name)
    return 0


def _visible(names_and_types, include_hidden):
    return sorted((n, t) for n, t in names_and_types if include_hidden or not is_hidden(n))


def _split_actions(services, include_hidden):
    """Split services into (plain services, action names) as ros2 node info shows them."""
    actions = {}
    for name, types in services:
        if name.endswith('/_action/send_goal'):
            base = name[:-len('/_action/send_goal')]
            actions[base] = [t.replace('_SendGoal', '') for t in types]
    plain = [(n, t) for n, t in services if '/_action/' not in n]
    return _visible(plain, include_hidden), sorted(actions.items())


def run_info(args):
    wanted = absolute_node_name(args.node_name)
    with graph.cli_node() as node:
        ns, name = graph.find_node(node, wanted, max(args.spin_time, 2.0))
        # Endpoints arrive after the node itself: wait until the lists settle.

        def probe():
            return (node.get_subscriber_names_and_types_by_node(name, ns),
                    node.get_publisher_names_and_types_by_node(name, ns),
                    node.get_service_names_and_types_by_node(name, ns),
                    node.get_client_names_and_types_by_node(name, ns))

        try:
            subs, pubs, servers, clients = graph.settled(probe, args.spin_time)
        except Exception as exc:  # noqa: B902 - rclpy raises NodeNameNonExistentError & co
            raise ToolError(f"Unable to find node '{wanted}': {exc}") from None
        servers, action_servers = _split_actions(servers, args.include_hidden)
        clients, action_clients = _split_actions(clients, args.include_hidden)
        lines = [wanted]
        for title, items in (('Subscribers', _visible(subs, args.include_hidden)),
                             ('Publishers', _visible(pubs, args.include_hidden)),
                             ('Service Servers', servers), ('Service Clients', clients),
                             ('Action Servers', action_servers),
                             ('Action Clients', action_clients)):
            lines += format_names_and_types(title, items)
            if not items:
                lines.append('')
        print('\n'.join(lines))
    return 0
